"""Numba kernels of the GiiNav strapdown mechanisation and error-state transition.

Nominal state vector ``x`` (float64, length ``NX``), see :data:`NX` and the slices below:
``[lat, lon, h]`` (rad, rad, m), ``v_n`` (m/s, NED), ``q_nb`` (scalar first), ``b_a`` (m/s^2),
``b_g`` (rad/s), previous-interval increments ``dtheta_prev`` (rad) and ``dv_prev`` (m/s) used by the
coning/sculling corrections, the last raw gyro sample ``omega_last`` (rad/s) and wind ``w_n`` (m/s).

Error state (length 15 or 18): ``[dp_NED (m), dv_n (m/s), dtheta (rad, body-frame right
perturbation), db_a, db_g, (dw_n)]`` following ``docs/conventions.md``.

Earth constants come from :mod:`shared.earth`; :func:`radii_k` and :func:`gravity_k` are numba
copies of :func:`shared.earth.radii` / :func:`shared.earth.normal_gravity` (tested against them).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

from shared import earth

Arr = npt.NDArray[np.float64]

NX = 28
POS, VEL, QUAT, BA, BG, DTH, DVP, WLAST, WIND = 0, 3, 6, 10, 13, 16, 19, 22, 25

_A = earth.A
_E2 = earth.E2
_F = earth.F
_OM = earth.OMEGA_IE
_GE = earth.G_EQUATOR
_K = (earth.B * earth.G_POLE) / (earth.A * earth.G_EQUATOR) - 1.0
_MR = earth.OMEGA_IE**2 * earth.A**2 * earth.B / earth.GM


@nb.njit(cache=True)
def radii_k(lat: float) -> tuple[float, float]:
    """Meridian and prime-vertical radii (M, N) [m]."""
    s2 = math.sin(lat) ** 2
    w = math.sqrt(1.0 - _E2 * s2)
    return _A * (1.0 - _E2) / w**3, _A / w


@nb.njit(cache=True)
def gravity_k(lat: float, h: float) -> float:
    """WGS84 normal gravity magnitude [m/s^2] (same formula as shared.earth.normal_gravity)."""
    s2 = math.sin(lat) ** 2
    g0 = _GE * (1.0 + _K * s2) / math.sqrt(1.0 - _E2 * s2)
    return g0 * (1.0 - 2.0 / _A * (1.0 + _F + _MR - 2.0 * _F * s2) * h + 3.0 / _A**2 * h**2)


@nb.njit(cache=True)
def cross_k(a: Arr, b: Arr) -> Arr:
    """Cross product a x b of 3-vectors."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@nb.njit(cache=True)
def qmul_k(p: Arr, q: Arr) -> Arr:
    """Hamilton product p (x) q."""
    return np.array(
        [
            p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
            p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
            p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
            p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0],
        ]
    )


@nb.njit(cache=True)
def qexp_k(r: Arr) -> Arr:
    """Unit quaternion Exp(r) of a rotation vector r [rad]."""
    th = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if th < 1e-9:
        s = 0.5 - th * th / 48.0
        c = 1.0 - th * th / 8.0
    else:
        s = math.sin(0.5 * th) / th
        c = math.cos(0.5 * th)
    return np.array([c, s * r[0], s * r[1], s * r[2]])


@nb.njit(cache=True)
def dcm_k(q: Arr) -> Arr:
    """R(q) for q = [q0, q1, q2, q3], shape (3, 3)."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    R[0, 1] = 2 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2 * (q1 * q2 + q0 * q3)
    R[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    R[1, 2] = 2 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2 * (q2 * q3 + q0 * q1)
    R[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return R


@nb.njit(cache=True)
def omega_in_k(lat: float, h: float, v: Arr) -> tuple[Arr, Arr]:
    """(omega_ie^n, omega_en^n) [rad/s] in NED."""
    m, n = radii_k(lat)
    wie = np.array([_OM * math.cos(lat), 0.0, -_OM * math.sin(lat)])
    wen = np.array([v[1] / (n + h), -v[0] / (m + h), -v[1] * math.tan(lat) / (n + h)])
    return wie, wen


@nb.njit(cache=True)
def mech_step_k(x: Arr, f_b: Arr, w_b: Arr, dt: float) -> None:
    """One strapdown step in place (NED, curvilinear WGS84 position).

    Attitude: rotation vector with two-sample (previous-interval) coning correction,
    ``q+ = Exp(-omega_in^n dt) (x) q (x) Exp(dtheta + dtheta_prev x dtheta / 12)``.
    Velocity: rotation + sculling compensated increment, Coriolis/transport and gravity at the
    interval midpoint. Position: trapezoidal integration of VDMNav eq. (1) at the midpoint.
    ``f_b`` [m/s^2] and ``w_b`` [rad/s] are raw interval averages; biases are removed here.
    """
    lat, lon, h = x[0], x[1], x[2]
    v0 = x[VEL : VEL + 3].copy()
    q = x[QUAT : QUAT + 4].copy()
    dth = (w_b - x[BG : BG + 3]) * dt
    dv = (f_b - x[BA : BA + 3]) * dt
    dth_p = x[DTH : DTH + 3]
    dv_p = x[DVP : DVP + 3]
    phi = dth + cross_k(dth_p, dth) / 12.0
    dv_b = dv + 0.5 * cross_k(dth, dv) + (cross_k(dth_p, dv) + cross_k(dv_p, dth)) / 12.0
    R = dcm_k(q)
    dv_n0 = R @ dv_b
    v1 = v0.copy()
    lat_m, h_m = lat, h
    zeta = np.zeros(3)
    for _ in range(2):
        v_m = 0.5 * (v0 + v1)
        wie, wen = omega_in_k(lat_m, h_m, v_m)
        zeta = (wie + wen) * dt
        dv_n = dv_n0 - 0.5 * cross_k(zeta, dv_n0)
        g = gravity_k(lat_m, h_m)
        cor = cross_k(2.0 * wie + wen, v_m)
        v1 = v0 + dv_n - cor * dt
        v1[2] += g * dt
        h_m = h - 0.25 * (v0[2] + v1[2]) * dt
        m, _n = radii_k(lat_m)
        lat_m = lat + 0.25 * (v0[0] + v1[0]) * dt / (m + h_m)
    m, n = radii_k(lat_m)
    x[2] = h - 0.5 * (v0[2] + v1[2]) * dt
    x[0] = lat + 0.5 * (v0[0] + v1[0]) * dt / (m + h_m)
    x[1] = lon + 0.5 * (v0[1] + v1[1]) * dt / ((n + h_m) * math.cos(lat_m))
    x[VEL : VEL + 3] = v1
    qn = qmul_k(qmul_k(qexp_k(-zeta), q), qexp_k(phi))
    qn /= math.sqrt(qn[0] ** 2 + qn[1] ** 2 + qn[2] ** 2 + qn[3] ** 2)
    x[QUAT : QUAT + 4] = qn
    x[DTH : DTH + 3] = dth
    x[DVP : DVP + 3] = dv
    x[WLAST : WLAST + 3] = w_b


@nb.njit(cache=True)
def phi_step_k(phi: Arr, x: Arr, f_b: Arr, w_b: Arr, dt: float, tau_a: float, tau_g: float) -> None:
    """Accumulate the error-state transition in place: ``phi <- (I + F dt) phi``.

    F (continuous, NED-metre position error, body-frame attitude error):
    ``dp' = dv``; ``dv' = -R [f^]x dth - R db_a - [2 w_ie + w_en]x dv + e_D (2 g / R_E) dp_D``;
    ``dth' = -[w^_ib]x dth - db_g``; ``db' = -db / tau`` (tau <= 0: random walk); wind constant.
    """
    R = dcm_k(x[QUAT : QUAT + 4])
    fh = f_b - x[BA : BA + 3]
    wh = w_b - x[BG : BG + 3]
    wie, wen = omega_in_k(x[0], x[2], x[VEL : VEL + 3])
    c = 2.0 * wie + wen
    g = gravity_k(x[0], x[2])
    m, n = radii_k(x[0])
    re = math.sqrt(m * n)
    Sf = np.array([[0.0, -fh[2], fh[1]], [fh[2], 0.0, -fh[0]], [-fh[1], fh[0], 0.0]])
    Fva = -(R @ Sf)
    Fvv = -np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    Faa = -np.array([[0.0, -wh[2], wh[1]], [wh[2], 0.0, -wh[0]], [-wh[1], wh[0], 0.0]])
    p_rows = phi[0:3, :].copy()
    v_rows = phi[3:6, :].copy()
    a_rows = phi[6:9, :].copy()
    ba_rows = phi[9:12, :].copy()
    bg_rows = phi[12:15, :].copy()
    phi[0:3, :] += dt * v_rows
    dvr = Fvv @ v_rows + Fva @ a_rows - R @ ba_rows
    dvr[2, :] += (2.0 * g / re) * p_rows[2, :]
    phi[3:6, :] += dt * dvr
    phi[6:9, :] += dt * (Faa @ a_rows - bg_rows)
    if tau_a > 0.0:
        phi[9:12, :] -= (dt / tau_a) * ba_rows
    if tau_g > 0.0:
        phi[12:15, :] -= (dt / tau_g) * bg_rows


@nb.njit(cache=True)
def propagate_k(
    x: Arr, phi: Arr, imu: Arr, tau_a: float, tau_g: float, with_cov: bool
) -> float:
    """Propagate over IMU rows ``imu[k] = [dt, f_b(3), omega_b(3)]``; returns the summed dt."""
    total = 0.0
    for k in range(imu.shape[0]):
        dt = imu[k, 0]
        f = imu[k, 1:4].copy()
        w = imu[k, 4:7].copy()
        if with_cov:
            phi_step_k(phi, x, f, w, dt, tau_a, tau_g)
        mech_step_k(x, f, w, dt)
        total += dt
    return total
