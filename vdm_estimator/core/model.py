"""Protocols the filter core works against: a platform model and a sensor model.

A platform wraps generated dynamics (``f``, ``F``, ``G``, VDMNav eq. (1)-(15)); a sensor wraps a
generated observation (``h``, ``H``, eq. (17)-(20)) and knows how to turn a message into a
measurement. Nothing in the core assumes a state size: sizes are read from these objects.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]


class PlatformModel(Protocol):
    """Dynamics of one state layout (full or reduced) of one platform.

    Attributes
    ----------
    name : str
        Platform id (``"tp2"``, ``"concordes"``, ...).
    reduced : bool
        True for the reduced layout (coefficients frozen into ``p``).
    n_x, n_dx, n_w, n_u : int
        Nominal state, error state, noise input and command sizes.
    p : ndarray (n_p,)
        Parameter vector passed to the generated functions.
    qc : ndarray (n_w,)
        Continuous-time white-noise power spectral densities of ``w`` (diagonal of Qc).
    quat : slice | None
        Slice of the quaternion in the nominal state (renormalised after every step).
    """

    name: str
    reduced: bool
    n_x: int
    n_dx: int
    n_w: int
    n_u: int
    p: Arr
    qc: Arr
    quat: slice | None

    def f(self, x: Arr, u: Arr, out: Arr) -> None:
        """Continuous-time state derivative x_dot (n_x,) into ``out``."""

    def F(self, x: Arr, u: Arr, out: Arr) -> None:
        """Error-state Jacobian of x_dot (n_dx, n_dx) into ``out``."""

    def G(self, x: Arr, u: Arr, out: Arr) -> None:
        """Noise-input Jacobian (n_dx, n_w) into ``out``."""

    def retract(self, x: Arr, dx: Arr, out: Arr) -> None:
        """``out = x [+] dx`` (error state applied to the nominal state)."""

    def model_commands(self, u: Arr) -> Arr:
        """The commands ``f``, ``F``, ``G`` and the observations are fed for the autopilot's
        ``u`` (``u`` itself unless an actuator has a measured command table)."""

    def local(self, x: Arr, x_ref: Arr) -> Arr:
        """Error state ``dx`` with ``x = x_ref [+] dx``."""


class SensorModel(Protocol):
    """Observation of one sensor stream, bound to a platform layout.

    Attributes
    ----------
    name : str
        Stream name (flight-log suffix: ``imu``, ``gnss_pos``, ...).
    dim : int
        Measurement size m.
    gate : float
        Chi-square threshold on the normalised innovation squared (m degrees of freedom).
    """

    @property
    def name(self) -> str: ...

    @property
    def dim(self) -> int: ...

    @property
    def gate(self) -> float: ...

    def bind(self, platform: PlatformModel) -> None:
        """Attach to a platform layout (called at start and after a state reduction)."""

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """``(z, R)`` of a message: measurement (m,) and noise covariance (m, m)."""

    def observe(self, x: Arr, u: Arr, z: Arr, y_out: Arr, H_out: Arr) -> None:
        """Innovation ``y = z - h(x, u)`` (m,) and its Jacobian ``H`` (m, n_dx) w.r.t. the error
        state, both in the units of ``R``; ``u`` is the command in force."""


def check_sizes(platform: PlatformModel, x: Arr, P: Arr, where: str) -> None:
    """Raise ValueError naming ``where`` if ``x``/``P`` do not fit ``platform``."""
    if x.shape != (platform.n_x,):
        raise ValueError(f"{where}: state has shape {x.shape}, platform needs ({platform.n_x},)")
    if P.shape != (platform.n_dx, platform.n_dx):
        raise ValueError(
            f"{where}: covariance has shape {P.shape}, platform needs "
            f"({platform.n_dx}, {platform.n_dx})"
        )
