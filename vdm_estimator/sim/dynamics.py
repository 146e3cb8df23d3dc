"""Rigid-body dynamics over the rotating WGS84 Earth (numba), VDMNav eq. (1)-(4), with RK4.

State ``x`` (layout ``X_*`` in :mod:`vdm_estimator.sim.layout`): ``[lat, lon, h]``, ``v_n``,
``q_nb``, ``omega_ib^b``, actuators (4), running integrals of the IMU specific force (at the IMU
lever arm, ``f_b + (dOmega + Omega Omega) r_bI`` of eq. (17)) and of ``omega_b``. Gravity is WGS84
normal gravity (Somigliana + free-air, the same formula as :mod:`shared.earth`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shared import earth
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.truth_model import actuator_rates, air_density, forces_moments

Arr = np.ndarray
_A, _E2, _F, _OM = earth.A, earth.E2, earth.F, earth.OMEGA_IE
_GE, _K, _MR = earth.G_EQUATOR, earth._K_SOMIGLIANA, earth._M_RATIO


@njit(cache=True)
def radii_nb(lat: float) -> tuple[float, float]:
    """Meridian and prime-vertical radii [m] (numba copy of :func:`shared.earth.radii`)."""
    s2 = math.sin(lat) ** 2
    w = math.sqrt(1.0 - _E2 * s2)
    return _A * (1.0 - _E2) / w**3, _A / w


@njit(cache=True)
def gravity_nb(lat: float, h: float) -> float:
    """Normal gravity [m/s^2] (numba copy of :func:`shared.earth.normal_gravity`)."""
    s2 = math.sin(lat) ** 2
    g0 = _GE * (1.0 + _K * s2) / math.sqrt(1.0 - _E2 * s2)
    return g0 * (1.0 - 2.0 / _A * (1.0 + _F + _MR - 2.0 * _F * s2) * h + 3.0 / _A**2 * h**2)


@njit(cache=True)
def dcm(q: Arr, R: Arr) -> None:
    """R_nb of a unit quaternion into ``R`` (3, 3)."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    R[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    R[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    R[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    R[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    R[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3


@njit(cache=True)
def cross(a: Arr, b: Arr) -> Arr:
    """a x b, shape (3,)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def derivative(x: Arr, u: Arr, w_n: Arr, P: Arr, xdot: Arr, aux: Arr) -> None:
    """State derivative ``xdot`` (NX,) for commands ``u`` (4,) and wind ``w_n`` (3,).

    ``aux`` (12,) receives ``[omega_dot (3), f_b at CoM (3), V, alpha, beta, thrust, torque, rho]``.
    Implements eq. (1)-(4) and the actuator dynamics of :func:`actuator_rates`."""
    lat, h = x[0], x[2]
    v = x[L.X_V : L.X_V + 3]
    q = x[L.X_Q : L.X_Q + 4]
    w = x[L.X_W : L.X_W + 3]
    a = x[L.X_A : L.X_A + 4]
    R = np.empty((3, 3))
    dcm(q, R)
    M, N = radii_nb(lat)
    # eq. (1)
    xdot[0] = v[0] / (M + h)
    xdot[1] = v[1] / ((N + h) * math.cos(lat))
    xdot[2] = -v[2]
    # air-relative velocity and forces
    dv = v - w_n
    V_b = R.T @ dv
    rho = air_density(h, P[L.RHO0])
    F_b = np.empty(3)
    M_b = np.empty(3)
    T, Q = forces_moments(V_b, w, a, rho, P, F_b, M_b)
    f_b = F_b / P[L.MASS]
    # eq. (2)
    w_ie = np.array([_OM * math.cos(lat), 0.0, -_OM * math.sin(lat)])
    w_en = np.array([v[1] / (N + h), -v[0] / (M + h), -v[1] * math.tan(lat) / (N + h)])
    acc = R @ f_b - cross(w_en + 2.0 * w_ie, v)
    acc[2] += gravity_nb(lat, h)
    xdot[L.X_V : L.X_V + 3] = acc
    # eq. (3)
    w_nb = w - R.T @ (w_ie + w_en)
    xdot[L.X_Q] = 0.5 * (-q[1] * w_nb[0] - q[2] * w_nb[1] - q[3] * w_nb[2])
    xdot[L.X_Q + 1] = 0.5 * (q[0] * w_nb[0] + q[2] * w_nb[2] - q[3] * w_nb[1])
    xdot[L.X_Q + 2] = 0.5 * (q[0] * w_nb[1] - q[1] * w_nb[2] + q[3] * w_nb[0])
    xdot[L.X_Q + 3] = 0.5 * (q[0] * w_nb[2] + q[1] * w_nb[1] - q[2] * w_nb[0])
    # eq. (4) with I = [[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]]
    jx, jy, jz, jxz = P[L.JX], P[L.JY], P[L.JZ], P[L.JXZ]
    Iw = np.array([jx * w[0] - jxz * w[2], jy * w[1], jz * w[2] - jxz * w[0]])
    rhs = M_b - cross(w, Iw)
    det = jx * jz - jxz * jxz
    wd = np.array(
        [(jz * rhs[0] + jxz * rhs[2]) / det, rhs[1] / jy, (jxz * rhs[0] + jx * rhs[2]) / det]
    )
    xdot[L.X_W : L.X_W + 3] = wd
    # actuators (eq. (5) analogue of the truth)
    V, alpha, beta = math.sqrt(V_b @ V_b), math.atan2(V_b[2], V_b[0]), 0.0
    if V > 1e-6:
        beta = math.asin(min(max(V_b[1] / V, -1.0), 1.0))
    adot = np.empty(4)
    actuator_rates(a, u, V, rho, Q, P, adot)
    xdot[L.X_A : L.X_A + 4] = adot
    # IMU integrals: specific force at the IMU lever arm and angular rate
    r_I = np.array([P[L.RIX], P[L.RIY], P[L.RIZ]])
    f_I = f_b + cross(wd, r_I) + cross(w, cross(w, r_I))
    xdot[L.X_SF : L.X_SF + 3] = f_I
    xdot[L.X_SW : L.X_SW + 3] = w
    aux[0:3] = wd
    aux[3:6] = f_b
    aux[6], aux[7], aux[8] = V, alpha, beta
    aux[9], aux[10], aux[11] = T, Q, rho


@njit(cache=True)
def rk4_step(x: Arr, u: Arr, w0: Arr, w1: Arr, P: Arr, dt: float, aux: Arr) -> Arr:
    """One RK4 step of :func:`derivative` (wind linear from ``w0`` to ``w1`` over the step).

    The quaternion is renormalised afterwards; ``aux`` gets the values at the step's start."""
    k1 = np.empty(L.NX)
    k2 = np.empty(L.NX)
    k3 = np.empty(L.NX)
    k4 = np.empty(L.NX)
    tmp = np.empty(12)
    wm = 0.5 * (w0 + w1)
    derivative(x, u, w0, P, k1, aux)
    derivative(x + 0.5 * dt * k1, u, wm, P, k2, tmp)
    derivative(x + 0.5 * dt * k2, u, wm, P, k3, tmp)
    derivative(x + dt * k3, u, w1, P, k4, tmp)
    xn = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    qn = xn[L.X_Q : L.X_Q + 4]
    xn[L.X_Q : L.X_Q + 4] = qn / math.sqrt(qn @ qn)
    return xn
