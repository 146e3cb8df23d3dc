"""Per-stream circular buffer of timestamped samples (VDMNav Sec. IV-C).

Samples are kept sorted by GPS time ``t_ns`` in a fixed-capacity circular array. In-order pushes
are O(1); an out-of-order push shifts the (few) newer samples by one slot. When the buffer is full
the oldest sample is overwritten (wrap-around). A second sample with the same ``t_ns`` is a
duplicate and is rejected.
"""

from __future__ import annotations

import enum
from collections.abc import Iterator
from typing import Generic, TypeVar

T = TypeVar("T")


class Push(enum.Enum):
    """Outcome of :meth:`RingBuffer.push`."""

    OK = "ok"
    OUT_OF_ORDER = "out_of_order"
    DUPLICATE = "duplicate"
    TOO_OLD = "too_old"


class RingBuffer(Generic[T]):
    """Fixed-capacity, time-sorted circular buffer.

    Parameters
    ----------
    capacity
        Maximum number of samples kept (>= 1).
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"RingBuffer: capacity must be >= 1, got {capacity}")
        self._cap = capacity
        self._t = [0] * capacity
        self._v: list[T | None] = [None] * capacity
        self._head = 0  # physical index of the oldest sample
        self._n = 0

    def __len__(self) -> int:
        return self._n

    @property
    def capacity(self) -> int:
        """Maximum number of samples."""
        return self._cap

    def _phys(self, i: int) -> int:
        return (self._head + i) % self._cap

    def t_at(self, i: int) -> int:
        """Time stamp of the ``i``-th oldest sample."""
        return self._t[self._phys(i)]

    def value_at(self, i: int) -> T:
        """Value of the ``i``-th oldest sample."""
        v = self._v[self._phys(i)]
        assert v is not None
        return v

    def oldest_t(self) -> int | None:
        """Time of the oldest sample, or None when empty."""
        return self.t_at(0) if self._n else None

    def newest_t(self) -> int | None:
        """Time of the newest sample, or None when empty."""
        return self.t_at(self._n - 1) if self._n else None

    def _lower_bound(self, t_ns: int, hi: int | None = None) -> int:
        """Logical index of the first sample with time >= t_ns (searching ``[0, hi)``)."""
        t, head, cap = self._t, self._head, self._cap
        lo, hi = 0, self._n if hi is None else hi
        while lo < hi:
            mid = (lo + hi) // 2
            if t[(head + mid) % cap] < t_ns:
                lo = mid + 1
            else:
                hi = mid
        return lo

    def push(self, t_ns: int, value: T) -> Push:
        """Insert a sample at its time-sorted place.

        Returns :attr:`Push.DUPLICATE` if a sample with the same time exists, :attr:`Push.TOO_OLD`
        if the buffer is full and the sample is older than every kept sample, otherwise
        :attr:`Push.OK` (appended) or :attr:`Push.OUT_OF_ORDER` (inserted before newer ones).
        """
        n = self._n
        if n == 0 or t_ns > self._t[(self._head + n - 1) % self._cap]:
            self._append(t_ns, value)
            return Push.OK
        pos = self._lower_bound(t_ns)
        if pos < self._n and self.t_at(pos) == t_ns:
            return Push.DUPLICATE
        if self._n == self._cap:
            if pos == 0:
                return Push.TOO_OLD
            self._drop_front(1)
            pos -= 1
        # shift [pos, n) one slot to the right
        for i in range(self._n, pos, -1):
            dst, src = self._phys(i), self._phys(i - 1)
            self._t[dst], self._v[dst] = self._t[src], self._v[src]
        p = self._phys(pos)
        self._t[p], self._v[p] = t_ns, value
        self._n += 1
        return Push.OUT_OF_ORDER

    def _append(self, t_ns: int, value: T) -> None:
        if self._n == self._cap:
            self._drop_front(1)
        p = (self._head + self._n) % self._cap
        self._t[p], self._v[p] = t_ns, value
        self._n += 1

    def _drop_front(self, k: int) -> None:
        v, cap = self._v, self._cap
        for _ in range(k):
            v[self._head] = None
            self._head = (self._head + 1) % cap
        self._n -= k

    def drop_older_than(self, t_ns: int) -> int:
        """Remove samples with time < t_ns; returns how many were removed."""
        if self._n == 0 or self._t[self._head] >= t_ns:
            return 0
        k = self._lower_bound(t_ns)
        self._drop_front(k)
        return k

    def get(self, t_ns: int) -> T | None:
        """The sample stamped exactly ``t_ns``, or None."""
        pos = self._lower_bound(t_ns)
        if pos < self._n and self.t_at(pos) == t_ns:
            return self.value_at(pos)
        return None

    def _last_below(self, t_ns: int) -> int:
        """Logical index of the newest sample with time < t_ns (-1 if none); checks the two
        newest first (the usual recent query), else binary search."""
        n = self._n
        if n:
            t, head, cap = self._t, self._head, self._cap
            if t[(head + n - 1) % cap] < t_ns:
                return n - 1
            if n > 1 and t[(head + n - 2) % cap] < t_ns:
                return n - 2
            return self._lower_bound(t_ns, n - 2) - 1
        return -1

    def latest_at_or_before(self, t_ns: int) -> tuple[int, T] | None:
        """Newest sample with time <= t_ns as ``(t_ns, value)``, or None."""
        pos = self._last_below(t_ns + 1)
        if pos < 0:
            return None
        p = (self._head + pos) % self._cap
        return self._t[p], self._v[p]  # type: ignore[return-value]

    def between(self, t_lo_ns: int, t_hi_ns: int) -> list[tuple[int, T]]:
        """Samples with ``t_lo_ns <= t < t_hi_ns`` in time order."""
        n = self._n
        if n == 0:
            return []
        t, v, head, cap = self._t, self._v, self._head, self._cap
        if t[(head + n - 1) % cap] < t_lo_ns or t[head] >= t_hi_ns:
            return []
        hi = self._last_below(t_hi_ns)
        lo = hi
        while lo >= 0 and t[(head + lo) % cap] >= t_lo_ns:
            lo -= 1
        out = []
        for i in range(lo + 1, hi + 1):
            p = (head + i) % cap
            out.append((t[p], v[p]))
        return out  # type: ignore[return-value]

    def __iter__(self) -> Iterator[tuple[int, T]]:
        for i in range(self._n):
            yield self.t_at(i), self.value_at(i)
