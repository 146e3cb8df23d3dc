"""Saved states and covariances at filter epochs, for back-propagation (VDMNav Sec. IV-C).

Preallocated circular storage indexed by the integer epoch number ``k``; memory is bounded by
``capacity`` = retention / period + 2 slots of one state and one covariance each.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]


class IndexProjection:
    """Converter ``(x, P) -> (x[ix], P[idx][:, idx])`` (a state reduction by index lists);
    :meth:`StateHistory.rebuild` applies it to all saved epochs at once."""

    def __init__(self, ix: npt.NDArray[np.int64], idx: npt.NDArray[np.int64]) -> None:
        self.ix, self.idx = ix, idx

    def __call__(self, x: Arr, P: Arr) -> tuple[Arr, Arr]:
        return x[self.ix].copy(), P[np.ix_(self.idx, self.idx)].copy()


class StateHistory:
    """Circular store of ``(x, P)`` saved at epochs ``k`` (the prior, before that epoch's updates),
    each with an optional opaque ``aux`` object (the filter's bookkeeping outside ``x`` and ``P``).

    Parameters
    ----------
    capacity
        Number of epochs kept.
    n_x, n_dx
        Nominal state size and error-state (covariance) size.
    """

    def __init__(self, capacity: int, n_x: int, n_dx: int) -> None:
        if capacity < 2:
            raise ValueError(f"StateHistory: capacity must be >= 2, got {capacity}")
        self.capacity = capacity
        self.n_x, self.n_dx = n_x, n_dx
        self._x = np.zeros((capacity, n_x))
        self._P = np.zeros((capacity, n_dx, n_dx))
        self._k = np.full(capacity, -(2**62), dtype=np.int64)
        self._aux: list[Any] = [None] * capacity
        self.k_min: int | None = None
        self.k_max: int | None = None

    def nbytes(self) -> int:
        """Memory held by the saved states [bytes]."""
        return int(self._x.nbytes + self._P.nbytes + self._k.nbytes)

    def save(self, k: int, x: Arr, P: Arr, aux: Any = None) -> None:
        """Save the state, covariance and ``aux`` of epoch ``k`` (later epochs are forgotten)."""
        i = k % self.capacity
        self._x[i] = x
        self._P[i] = P
        self._aux[i] = aux
        self._k[i] = k
        self.k_max = k
        lo = k - self.capacity + 1
        if self.k_min is None or self.k_min > k:
            self.k_min = k
        self.k_min = max(self.k_min, lo)

    def has(self, k: int) -> bool:
        """Whether epoch ``k`` is stored."""
        if self.k_min is None or self.k_max is None or not self.k_min <= k <= self.k_max:
            return False
        return bool(self._k[k % self.capacity] == k)

    def restore(self, k: int, x_out: Arr, P_out: Arr) -> Any:
        """Copy the saved state of epoch ``k`` into ``x_out``, ``P_out``; drop later epochs.
        Returns the ``aux`` saved with it."""
        if not self.has(k):
            raise KeyError(f"StateHistory: epoch {k} not stored (range {self.k_min}..{self.k_max})")
        i = k % self.capacity
        x_out[:] = self._x[i]
        P_out[:] = self._P[i]
        self.k_max = k
        return self._aux[i]

    def rebuild(self, n_x: int, n_dx: int, convert: Callable[[Arr, Arr], tuple[Arr, Arr]]) -> None:
        """Re-size the storage and convert every saved epoch with ``convert(x, P) -> (x', P')``."""
        old_x, old_P, old_k = self._x, self._P, self._k
        self.n_x, self.n_dx = n_x, n_dx
        if isinstance(convert, IndexProjection):
            self._x = np.ascontiguousarray(old_x[:, convert.ix])
            self._P = np.ascontiguousarray(old_P[:, convert.idx][:, :, convert.idx])
            return
        self._x = np.zeros((self.capacity, n_x))
        self._P = np.zeros((self.capacity, n_dx, n_dx))
        self._k = old_k.copy()
        if self.k_min is None or self.k_max is None:
            return
        for k in range(self.k_min, self.k_max + 1):
            i = k % self.capacity
            if old_k[i] == k:
                self._x[i], self._P[i] = convert(old_x[i], old_P[i])
