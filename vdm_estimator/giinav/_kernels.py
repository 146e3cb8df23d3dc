"""Numba kernels of the GiiNav strapdown mechanisation and error-state transition.

Nominal state vector ``x`` (float64, length ``NX``), see :data:`NX` and the slices below:
``[lat, lon, h]`` (rad, rad, m), ``v_n`` (m/s, NED), ``q_nb`` (scalar first), ``b_a`` (m/s^2),
``b_g`` (rad/s), previous-interval increments ``dtheta_prev`` (rad) and ``dv_prev`` (m/s) used
by the coning/sculling corrections, the last raw gyro sample ``omega_last`` (rad/s) and wind
``w_n`` (m/s).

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
def mv_k(R: Arr, v: Arr) -> Arr:
    """3x3 matrix times 3-vector without BLAS."""
    return np.array(
        [
            R[0, 0] * v[0] + R[0, 1] * v[1] + R[0, 2] * v[2],
            R[1, 0] * v[0] + R[1, 1] * v[1] + R[1, 2] * v[2],
            R[2, 0] * v[0] + R[2, 1] * v[1] + R[2, 2] * v[2],
        ]
    )


@nb.njit(cache=True)
def _qmul_s(
    a0: float, a1: float, a2: float, a3: float, b0: float, b1: float, b2: float, b3: float
) -> tuple[float, float, float, float]:
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@nb.njit(cache=True)
def _qexp_s(r0: float, r1: float, r2: float) -> tuple[float, float, float, float]:
    th = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if th < 1e-9:
        s = 0.5 - th * th / 48.0
        c = 1.0 - th * th / 8.0
    else:
        s = math.sin(0.5 * th) / th
        c = math.cos(0.5 * th)
    return c, s * r0, s * r1, s * r2


@nb.njit(cache=True)
def mech_step_k(x: Arr, f_b: Arr, w_b: Arr, dt: float) -> None:
    """One strapdown step in place (NED, curvilinear WGS84 position).

    Attitude: rotation vector with two-sample (previous-interval) coning correction,
    ``q+ = Exp(-omega_in^n dt) (x) q (x) Exp(dtheta + dtheta_prev x dtheta / 12)``.
    Velocity: rotation + sculling compensated increment, Coriolis/transport and gravity at the
    interval midpoint (one fixed-point iteration). Position: trapezoidal integration of VDMNav
    eq. (1) at the midpoint. ``f_b`` [m/s^2], ``w_b`` [rad/s] raw interval averages.
    """
    lat, lon, h = x[0], x[1], x[2]
    v0 = np.empty(3)
    v0[:] = x[VEL : VEL + 3]
    dth = np.empty(3)
    dv = np.empty(3)
    for i in range(3):
        dth[i] = (w_b[i] - x[BG + i]) * dt
        dv[i] = (f_b[i] - x[BA + i]) * dt
    dth_p = x[DTH : DTH + 3]
    dv_p = x[DVP : DVP + 3]
    c1 = cross_k(dth_p, dth)
    c2 = cross_k(dth, dv)
    c3 = cross_k(dth_p, dv)
    c4 = cross_k(dv_p, dth)
    phi = np.empty(3)
    dv_b = np.empty(3)
    for i in range(3):
        phi[i] = dth[i] + c1[i] / 12.0
        dv_b[i] = dv[i] + 0.5 * c2[i] + (c3[i] + c4[i]) / 12.0
    dv_n0 = mv_k(dcm_k(x[QUAT : QUAT + 4]), dv_b)
    v1 = v0.copy()
    lat_m, h_m = lat, h
    z0 = z1 = z2 = 0.0
    cos_l = math.cos(lat)
    for _ in range(2):
        vm0, vm1, vm2 = 0.5 * (v0[0] + v1[0]), 0.5 * (v0[1] + v1[1]), 0.5 * (v0[2] + v1[2])
        m, n = radii_k(lat_m)
        sl, cl = math.sin(lat_m), math.cos(lat_m)
        cos_l = cl
        ie0, ie2 = _OM * cl, -_OM * sl
        en0, en1, en2 = vm1 / (n + h_m), -vm0 / (m + h_m), -vm1 * sl / cl / (n + h_m)
        z0, z1, z2 = (ie0 + en0) * dt, en1 * dt, (ie2 + en2) * dt
        # dv_n = dv_n0 - 0.5 zeta x dv_n0
        d0 = dv_n0[0] - 0.5 * (z1 * dv_n0[2] - z2 * dv_n0[1])
        d1 = dv_n0[1] - 0.5 * (z2 * dv_n0[0] - z0 * dv_n0[2])
        d2 = dv_n0[2] - 0.5 * (z0 * dv_n0[1] - z1 * dv_n0[0])
        k0, k1, k2 = 2.0 * ie0 + en0, en1, 2.0 * ie2 + en2
        g = gravity_k(lat_m, h_m)
        v1[0] = v0[0] + d0 - (k1 * vm2 - k2 * vm1) * dt
        v1[1] = v0[1] + d1 - (k2 * vm0 - k0 * vm2) * dt
        v1[2] = v0[2] + d2 - (k0 * vm1 - k1 * vm0) * dt + g * dt
        h_m = h - 0.25 * (v0[2] + v1[2]) * dt
        lat_m = lat + 0.25 * (v0[0] + v1[0]) * dt / (m + h_m)
    m, n = radii_k(lat_m)
    x[2] = h - 0.5 * (v0[2] + v1[2]) * dt
    x[0] = lat + 0.5 * (v0[0] + v1[0]) * dt / (m + h_m)
    x[1] = lon + 0.5 * (v0[1] + v1[1]) * dt / ((n + h_m) * cos_l)
    x[VEL : VEL + 3] = v1
    e0, e1, e2, e3 = _qexp_s(-z0, -z1, -z2)
    p0, p1, p2, p3 = _qexp_s(phi[0], phi[1], phi[2])
    a0, a1, a2, a3 = _qmul_s(e0, e1, e2, e3, x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3])
    q0, q1, q2, q3 = _qmul_s(a0, a1, a2, a3, p0, p1, p2, p3)
    nq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    x[QUAT] = q0 / nq
    x[QUAT + 1] = q1 / nq
    x[QUAT + 2] = q2 / nq
    x[QUAT + 3] = q3 / nq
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
    m, n = radii_k(x[0])
    kg = 2.0 * gravity_k(x[0], x[2]) / math.sqrt(m * n)
    # Fva = -R [fh]x
    Fva = np.empty((3, 3))
    for i in range(3):
        Fva[i, 0] = -(R[i, 1] * fh[2] - R[i, 2] * fh[1])
        Fva[i, 1] = -(R[i, 2] * fh[0] - R[i, 0] * fh[2])
        Fva[i, 2] = -(R[i, 0] * fh[1] - R[i, 1] * fh[0])
    ka = dt / tau_a if tau_a > 0.0 else 0.0
    kb = dt / tau_g if tau_g > 0.0 else 0.0
    for j in range(phi.shape[1]):
        p2 = phi[2, j]
        v0, v1, v2 = phi[3, j], phi[4, j], phi[5, j]
        a0, a1, a2 = phi[6, j], phi[7, j], phi[8, j]
        b0, b1, b2 = phi[9, j], phi[10, j], phi[11, j]
        g0, g1, g2 = phi[12, j], phi[13, j], phi[14, j]
        phi[0, j] += dt * v0
        phi[1, j] += dt * v1
        phi[2, j] += dt * v2
        # -[c]x v
        cv0 = c[1] * v2 - c[2] * v1
        cv1 = c[2] * v0 - c[0] * v2
        cv2 = c[0] * v1 - c[1] * v0
        for i in range(3):
            d = Fva[i, 0] * a0 + Fva[i, 1] * a1 + Fva[i, 2] * a2
            d -= R[i, 0] * b0 + R[i, 1] * b1 + R[i, 2] * b2
            phi[3 + i, j] += dt * d
        phi[3, j] -= dt * cv0
        phi[4, j] -= dt * cv1
        phi[5, j] += dt * (kg * p2 - cv2)
        # -[wh]x a - bg
        phi[6, j] += dt * (-(wh[1] * a2 - wh[2] * a1) - g0)
        phi[7, j] += dt * (-(wh[2] * a0 - wh[0] * a2) - g1)
        phi[8, j] += dt * (-(wh[0] * a1 - wh[1] * a0) - g2)
        phi[9, j] -= ka * b0
        phi[10, j] -= ka * b1
        phi[11, j] -= ka * b2
        phi[12, j] -= kb * g0
        phi[13, j] -= kb * g1
        phi[14, j] -= kb * g2


@nb.njit(cache=True)
def propagate_k(x: Arr, phi: Arr, imu: Arr, tau_a: float, tau_g: float, with_cov: bool) -> float:
    """Propagate over IMU rows ``imu[k] = [dt, f_b(3), omega_b(3)]``; returns the summed dt.

    Returns NaN (state untouched from that row on) if a row holds a non-finite value.
    """
    total = 0.0
    for k in range(imu.shape[0]):
        dt = imu[k, 0]
        f = imu[k, 1:4]
        w = imu[k, 4:7]
        for i in range(1, 7):
            if not math.isfinite(imu[k, i]):
                return math.nan
        if with_cov:
            phi_step_k(phi, x, f, w, dt, tau_a, tau_g)
        mech_step_k(x, f, w, dt)
        total += dt
    return total


@nb.njit(cache=True)
def joseph_update_k(P: Arr, H: Arr, R: Arr, y: Arr, gate: float) -> tuple[bool, float, Arr]:
    """Gated Kalman update, Joseph form, in place on P. Returns (accepted, NIS, dx)."""
    n = P.shape[0]
    PHt = P @ H.T
    S = H @ PHt + R
    Sinv = np.linalg.inv(S)
    nis = float(y @ (Sinv @ y))
    if not (nis <= gate):
        return False, nis, np.zeros(n)
    Kg = PHt @ Sinv
    IKH = np.eye(n) - Kg @ H
    Pn = IKH @ P @ IKH.T + Kg @ R @ Kg.T
    for i in range(n):
        for j in range(n):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])
    return True, nis, Kg @ y
