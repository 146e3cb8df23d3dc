"""Time series of positions, the unit every metric works on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared import earth

Arr = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Trajectory:
    """Positions of one method (or the reference) over time.

    ``t_ns``: GPS time, int64 (N,), strictly increasing; ``lla``: (N, 3) [rad, rad, m].
    ``v_n`` and ``wind_n`` (N, 3) are optional (the reference carries them for the wind floor).
    """

    name: str
    t_ns: npt.NDArray[np.int64]
    lla: Arr
    v_n: Arr | None = None
    wind_n: Arr | None = None
    #: 1-sigma of the position (N, E, D) [m] and velocity (N, E, D) [m/s], when the method has one
    sigma_pos: Arr | None = None
    sigma_vel: Arr | None = None

    def __post_init__(self) -> None:
        n = len(self.t_ns)
        if self.lla.shape != (n, 3):
            raise ValueError(f"{self.name}: lla has shape {self.lla.shape}, expected ({n}, 3)")
        if n and np.any(np.diff(self.t_ns) <= 0):
            raise ValueError(f"{self.name}: time stamps are not strictly increasing")
        pairs = (("v_n", self.v_n), ("wind_n", self.wind_n), ("sigma_pos", self.sigma_pos),
                 ("sigma_vel", self.sigma_vel))  # fmt: skip
        for label, arr in pairs:
            if arr is not None and arr.shape != (n, 3):
                raise ValueError(f"{self.name}: {label} has shape {arr.shape}, expected ({n}, 3)")

    def window(self, t0_ns: int, t1_ns: int) -> Trajectory:
        """The samples with ``t0_ns <= t < = t1_ns``."""
        m = (self.t_ns >= t0_ns) & (self.t_ns <= t1_ns)
        return Trajectory(
            self.name,
            self.t_ns[m],
            self.lla[m],
            None if self.v_n is None else self.v_n[m],
            None if self.wind_n is None else self.wind_n[m],
            None if self.sigma_pos is None else self.sigma_pos[m],
            None if self.sigma_vel is None else self.sigma_vel[m],
        )

    def interp_lla(self, t_ns: npt.NDArray[np.int64]) -> Arr:
        """Positions linearly interpolated at ``t_ns`` (NaN outside the covered span)."""
        return self.interp(self.lla, t_ns)

    def interp(self, a: Arr, t_ns: npt.NDArray[np.int64]) -> Arr:
        """Columns of ``a`` (N, k) linearly interpolated at ``t_ns`` (NaN outside the span)."""
        t = (self.t_ns - self.t_ns[0]).astype(np.float64)
        tq = (t_ns - self.t_ns[0]).astype(np.float64)
        out = np.empty((len(t_ns), a.shape[1]))
        for k in range(a.shape[1]):
            out[:, k] = np.interp(tq, t, a[:, k], left=np.nan, right=np.nan)
        return out


def ned_error(lla: Arr, lla_ref: Arr) -> Arr:
    """Local NED position error [m] of ``lla`` w.r.t. ``lla_ref``, both (N, 3).

    Uses the radii of curvature at the reference point: exact to millimetres for the
    kilometre-level errors that occur here."""
    lat = lla_ref[:, 0]
    s2 = np.sin(lat) ** 2
    w = np.sqrt(1.0 - earth.E2 * s2)
    m = earth.A * (1.0 - earth.E2) / w**3
    n = earth.A / w
    h = lla_ref[:, 2]
    d = lla - lla_ref
    dlon = (d[:, 1] + np.pi) % (2.0 * np.pi) - np.pi
    return np.stack([d[:, 0] * (m + h), dlon * (n + h) * np.cos(lat), -d[:, 2]], axis=1)
