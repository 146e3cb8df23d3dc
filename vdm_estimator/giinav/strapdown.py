"""Strapdown INS mechanisation in local-level NED over WGS84 (public, array-friendly API).

The maths lives in the numba kernel :func:`vdm_estimator.giinav._kernels.mech_step_k`:
rotation-vector attitude update with the two-sample (previous-interval) coning correction,
``q+ = Exp(-omega_in^n dt) (x) q (x) Exp(dtheta + dtheta_prev x dtheta / 12)``; velocity from the
rotation- and sculling-compensated increment ``dv + dtheta x dv / 2 + (dtheta_prev x dv +
dv_prev x dtheta) / 12`` rotated to NED with the half-interval n-frame rotation, plus gravity
(:func:`shared.earth.normal_gravity`) and Coriolis/transport terms at the interval midpoint;
position [lat, lon, h] by trapezoidal integration of VDMNav eq. (1) (``r_dot = D^-1 v_n``).
IMU samples are interval averages (``f_b`` m/s^2, ``omega_b`` rad/s) stamped at interval end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared.rotations import quat_normalize
from vdm_estimator.giinav import _kernels as kern

Arr = npt.NDArray[np.float64]


@dataclass
class NavState:
    """Nominal navigation state: ``lla`` [rad, rad, m], ``v_n`` [m/s], ``q_nb`` (4,),
    accelerometer / gyro biases ``b_a`` [m/s^2], ``b_g`` [rad/s] removed from the samples."""

    lla: Arr
    v_n: Arr
    q_nb: Arr
    b_a: Arr
    b_g: Arr


class Strapdown:
    """Free-running INS (no filter). ``step`` one sample or ``run`` an array of samples."""

    def __init__(self, t_ns: int, state: NavState) -> None:
        self.t_ns = int(t_ns)
        self.x = np.zeros(kern.NX)
        self.x[kern.POS : kern.POS + 3] = state.lla
        self.x[kern.VEL : kern.VEL + 3] = state.v_n
        self.x[kern.QUAT : kern.QUAT + 4] = quat_normalize(np.asarray(state.q_nb, float))
        self.x[kern.BA : kern.BA + 3] = state.b_a
        self.x[kern.BG : kern.BG + 3] = state.b_g

    def step(self, t_ns: int, f_b: Arr, omega_b: Arr) -> None:
        """One IMU sample stamped ``t_ns`` (interval end)."""
        self.run(
            np.array([t_ns], dtype=np.int64), np.reshape(f_b, (1, 3)), np.reshape(omega_b, (1, 3))
        )

    def run(self, t_ns: npt.NDArray[np.int64], f_b: Arr, omega_b: Arr) -> None:
        """Samples ``t_ns`` (k,) strictly increasing, ``f_b``/``omega_b`` (k, 3)."""
        t = np.asarray(t_ns, dtype=np.int64)
        rows = np.empty((t.size, 7))
        rows[:, 0] = np.diff(np.concatenate([[self.t_ns], t])) * 1e-9
        if t.size and not rows[:, 0].min() > 0.0:
            raise ValueError(f"Strapdown.run: sample times must increase after {self.t_ns}")
        rows[:, 1:4] = f_b
        rows[:, 4:7] = omega_b
        if not np.isfinite(kern.propagate_k(self.x, np.eye(15), rows, 0.0, 0.0, False)):
            raise ValueError("Strapdown.run: non-finite IMU sample")
        if t.size:
            self.t_ns = int(t[-1])

    def state(self) -> NavState:
        """Current nominal state (copies)."""
        x = self.x
        return NavState(
            x[0:3].copy(), x[3:6].copy(), x[6:10].copy(), x[10:13].copy(), x[13:16].copy()
        )
