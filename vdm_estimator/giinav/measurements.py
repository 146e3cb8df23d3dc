"""Observation models of GiiNav: each returns ``(y, H, R)`` (innovation, Jacobian, noise).

Error state: ``[dp_NED, dv_n, dtheta_b, db_a, db_g, (dw_n)]`` (see ``_kernels``), ``n`` its size.
The innovation is ``z - h(x_hat)`` expressed so that ``y ~ H dx + noise``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from shared import earth
from shared.rotations import quat_to_dcm, skew
from vdm_estimator.giinav._kernels import BG, POS, QUAT, VEL, WIND, WLAST

Arr = npt.NDArray[np.float64]


def omega_nb_b(x: Arr) -> Arr:
    """Body rate w.r.t. NED, ``omega_ib^b - b_g - R_bn omega_in^n`` [rad/s], shape (3,)."""
    R = quat_to_dcm(x[QUAT : QUAT + 4])
    lat, h = float(x[POS]), float(x[POS + 2])
    w_in = earth.omega_ie_n(lat) + earth.omega_en_n(lat, h, x[VEL : VEL + 3])
    return np.asarray(x[WLAST : WLAST + 3] - x[BG : BG + 3] - R.T @ w_in)


def gnss_position(
    x: Arr, n: int, lla_meas: Arr, sigma_ned: Arr, lever: Arr, dt_off: float
) -> tuple[Arr, Arr, Arr]:
    """Antenna position (VDMNav eq. (19)): ``r + D^-1 (R_nb r_bG) + D^-1 v_n dt_off``.

    ``lla_meas`` [rad, rad, m]; ``sigma_ned`` (3,) [m]; ``dt_off`` [s] measurement time minus
    state time (small). Innovation in NED metres.
    """
    R = quat_to_dcm(x[QUAT : QUAT + 4])
    lat, h = float(x[POS]), float(x[POS + 2])
    M, N = earth.radii(lat)
    off_n = R @ lever + x[VEL : VEL + 3] * dt_off
    y = np.array(
        [
            (lla_meas[0] - x[POS]) * (M + h) - off_n[0],
            (lla_meas[1] - x[POS + 1]) * (N + h) * math.cos(lat) - off_n[1],
            -(lla_meas[2] - h) - off_n[2],
        ]
    )
    H = np.zeros((3, n))
    H[:, 0:3] = np.eye(3)
    H[:, 3:6] = np.eye(3) * dt_off
    H[:, 6:9] = -R @ skew(lever)
    return y, H, np.diag(np.asarray(sigma_ned, float) ** 2)


def gnss_velocity(x: Arr, n: int, v_meas: Arr, sigma: Arr, lever: Arr) -> tuple[Arr, Arr, Arr]:
    """Antenna velocity ``v_n + R_nb (omega_nb^b x r_bG)``; ``sigma`` (3,) [m/s].

    The attitude Jacobian includes the rotation of ``omega_in`` into body; the dependence of
    ``omega_in`` on position/velocity (~1e-7 /s per m/s) is neglected.
    """
    R = quat_to_dcm(x[QUAT : QUAT + 4])
    wl = np.cross(omega_nb_b(x), lever)
    y = np.asarray(v_meas, float) - x[VEL : VEL + 3] - R @ wl
    lat, h = float(x[POS]), float(x[POS + 2])
    u = R.T @ (earth.omega_ie_n(lat) + earth.omega_en_n(lat, h, x[VEL : VEL + 3]))
    H = np.zeros((3, n))
    H[:, 3:6] = np.eye(3)
    H[:, 6:9] = -R @ skew(wl) + R @ skew(lever) @ skew(u)
    H[:, 12:15] = R @ skew(lever)
    return y, H, np.diag(np.asarray(sigma, float) ** 2)


def air_velocity_body(x: Arr) -> Arr:
    """Air-relative velocity in body ``V_b = R_nb^T (v_n - w_n)`` [m/s], shape (3,)."""
    R = quat_to_dcm(x[QUAT : QUAT + 4])
    return np.asarray(R.T @ (x[VEL : VEL + 3] - x[WIND : WIND + 3]))


def airspeed_and_sideslip(
    x: Arr, n: int, tas: float, sigma_tas: float, sigma_side: float
) -> tuple[Arr, Arr, Arr]:
    """Pitot TAS along body x and synthetic zero lateral air velocity (PX4-style sideslip).

    ``z = [tas, 0]``, ``h = [V_b,x, V_b,y]``; needs the wind states (``n == 18``).
    """
    if n < 18:
        raise ValueError(f"airspeed fusion needs wind states (error-state size 18), got {n}")
    R = quat_to_dcm(x[QUAT : QUAT + 4])
    Vb = R.T @ (x[VEL : VEL + 3] - x[WIND : WIND + 3])
    y = np.array([tas - Vb[0], -Vb[1]])
    H = np.zeros((2, n))
    H[:, 3:6] = R.T[0:2, :]
    H[:, 6:9] = skew(Vb)[0:2, :]
    H[:, 15:18] = -R.T[0:2, :]
    return y, H, np.diag([sigma_tas**2, sigma_side**2])
