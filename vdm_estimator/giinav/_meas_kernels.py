"""Numba kernels of the GiiNav observation models and the error-state injection.

See :mod:`vdm_estimator.giinav.measurements` for the models' documentation.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

from vdm_estimator.giinav._kernels import (
    BA,
    BG,
    POS,
    QUAT,
    VEL,
    WIND,
    WLAST,
    _qexp_s,
    _qmul_s,
    cross_k,
    dcm_k,
    mv_k,
    omega_in_k,
    radii_k,
)

Arr = npt.NDArray[np.float64]


@nb.njit(cache=True)
def _skew(v: Arr) -> Arr:
    S = np.zeros((3, 3))
    S[0, 1], S[0, 2], S[1, 2] = -v[2], v[1], -v[0]
    S[1, 0], S[2, 0], S[2, 1] = v[2], -v[1], v[0]
    return S


@nb.njit(cache=True)
def gnss_pos_k(
    x: Arr, n: int, lla: Arr, sig: Arr, lever: Arr, dt_off: float
) -> tuple[Arr, Arr, Arr]:
    """Antenna position innovation (NED m), Jacobian (3, n), noise (3, 3)."""
    R = dcm_k(x[QUAT : QUAT + 4])
    lat, h = x[POS], x[POS + 2]
    M, N = radii_k(lat)
    off = mv_k(R, lever)
    y = np.empty(3)
    y[0] = (lla[0] - lat) * (M + h) - off[0] - x[VEL] * dt_off
    y[1] = (lla[1] - x[POS + 1]) * (N + h) * math.cos(lat) - off[1] - x[VEL + 1] * dt_off
    y[2] = -(lla[2] - h) - off[2] - x[VEL + 2] * dt_off
    H = np.zeros((3, n))
    Hl = -(R @ _skew(lever))
    Rm = np.zeros((3, 3))
    for i in range(3):
        H[i, i] = 1.0
        H[i, 3 + i] = dt_off
        H[i, 6:9] = Hl[i]
        Rm[i, i] = sig[i] * sig[i]
    return y, H, Rm


@nb.njit(cache=True)
def omega_nb_k(x: Arr) -> Arr:
    """omega_nb^b = omega_ib^b (last gyro) - b_g - R_bn omega_in^n [rad/s]."""
    R = dcm_k(x[QUAT : QUAT + 4])
    wie, wen = omega_in_k(x[POS], x[POS + 2], x[VEL : VEL + 3])
    w_in = mv_k(R.T.copy(), wie + wen)
    return x[WLAST : WLAST + 3] - x[BG : BG + 3] - w_in


@nb.njit(cache=True)
def gnss_vel_k(x: Arr, n: int, v: Arr, sig: Arr, lever: Arr) -> tuple[Arr, Arr, Arr]:
    """Antenna velocity innovation [m/s], Jacobian (3, n), noise (3, 3)."""
    R = dcm_k(x[QUAT : QUAT + 4])
    wl = cross_k(omega_nb_k(x), lever)
    y = v - x[VEL : VEL + 3] - mv_k(R, wl)
    H = np.zeros((3, n))
    wie, wen = omega_in_k(x[POS], x[POS + 2], x[VEL : VEL + 3])
    u = mv_k(R.T.copy(), wie + wen)
    Hb = R @ _skew(lever)
    Ha = -(R @ _skew(wl)) + Hb @ _skew(u)
    Rm = np.zeros((3, 3))
    for i in range(3):
        H[i, 3 + i] = 1.0
        H[i, 6:9] = Ha[i]
        H[i, 12:15] = Hb[i]
        Rm[i, i] = sig[i] * sig[i]
    return y, H, Rm


@nb.njit(cache=True)
def airspeed_k(x: Arr, n: int, tas: float, s_tas: float, s_side: float) -> tuple[Arr, Arr, Arr]:
    """[TAS - V_b,x, 0 - V_b,y], Jacobian (2, n), noise (2, 2)."""
    R = dcm_k(x[QUAT : QUAT + 4])
    Rt = R.T.copy()
    Vb = mv_k(Rt, x[VEL : VEL + 3] - x[WIND : WIND + 3])
    y = np.array([tas - Vb[0], -Vb[1]])
    H = np.zeros((2, n))
    S = _skew(Vb)
    for i in range(2):
        for j in range(3):
            H[i, 3 + j] = Rt[i, j]
            H[i, 6 + j] = S[i, j]
            H[i, 15 + j] = -Rt[i, j]
    Rm = np.zeros((2, 2))
    Rm[0, 0], Rm[1, 1] = s_tas * s_tas, s_side * s_side
    return y, H, Rm


@nb.njit(cache=True)
def inject_k(x: Arr, dx: Arr) -> None:
    """Add the error-state correction ``dx`` (15 or 18) to the nominal state in place."""
    lat, h = x[POS], x[POS + 2]
    M, N = radii_k(lat)
    x[POS] += dx[0] / (M + h)
    x[POS + 1] += dx[1] / ((N + h) * math.cos(lat))
    x[POS + 2] -= dx[2]
    for i in range(3):
        x[VEL + i] += dx[3 + i]
        x[BA + i] += dx[9 + i]
        x[BG + i] += dx[12 + i]
    if dx.size >= 18:
        for i in range(3):
            x[WIND + i] += dx[15 + i]
    e0, e1, e2, e3 = _qexp_s(dx[6], dx[7], dx[8])
    q0, q1, q2, q3 = _qmul_s(x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3], e0, e1, e2, e3)
    nq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if q0 < 0.0:
        nq = -nq
    x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3] = q0 / nq, q1 / nq, q2 / nq, q3 / nq
