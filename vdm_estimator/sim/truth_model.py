"""Truth aerodynamics, propeller/motor and actuator models (numba), richer than the VDM.

Lift and drag follow Beard & McLain's small-UAV model with stall blending (lift blends into flat
plate ``2 sign(a) sin^2 a cos a``), induced drag ``k (C_L0 + C_La a)^2``, rate and control
derivatives the VDM of VDMNav eq. (9)-(15) / (21)-(26) lacks (C_L_q, C_Y_p, C_Y_r, C_Y_da, C_Y_dr,
C_l_dr, C_n_p, C_n_da, ...), control-surface drag ``C_D_d |d|``, a sideslip drag ``C_D_b2 b^2``,
a DC motor driving a propeller with thrust and torque polynomials in the advance ratio
``J = V / (n D)`` (n in rev/s) and servo lag with rate and deflection limits.

Frames: wind-axis forces ``F_w = [-drag, side, -lift]`` rotated to body by ``R_bw^T`` of eq. (8).
Parameter indices: :mod:`vdm_estimator.sim.layout`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shared import atmosphere
from vdm_estimator.sim import layout as L  # noqa: N812

Arr = np.ndarray


@njit(cache=True)
def air_density(h: float, rho0: float) -> float:
    """ISA troposphere density [kg/m^3] at height ``h`` [m] scaled to sea-level ``rho0``
    (``shared.atmosphere``, compiled)."""
    return rho0 * (1.0 - atmosphere.LAPSE_PER_M * h) ** atmosphere.EXPONENT


@njit(cache=True)
def surfaces(a: Arr, P: Arr) -> tuple[float, float, float]:
    """(delta_a, delta_e, delta_r) [rad] from actuator states ``a`` (shape (4,)).

    Delta wing: ``a = [n, dL, dR, 0]``, ``delta_a = (dL - dR)/2``, ``delta_e = (dL + dR)/2``."""
    if P[L.DELTA_WING] > 0.5:
        return 0.5 * (a[1] - a[2]), 0.5 * (a[1] + a[2]), 0.0
    return a[1], a[2], a[3]


@njit(cache=True)
def stall_sigma(alpha: float, M: float, a0: float) -> float:
    """Stall blending weight sigma(alpha) in [0, 1] (0 attached flow, 1 flat plate)."""
    ep = math.exp(-M * (alpha - a0))
    em = math.exp(M * (alpha + a0))
    return (1.0 + ep + em) / ((1.0 + ep) * (1.0 + em))


@njit(cache=True)
def prop_thrust_torque(n: float, V: float, rho: float, P: Arr) -> tuple[float, float]:
    """Propeller thrust [N] and torque [N m] at speed ``n`` [rev/s] and airspeed ``V`` [m/s].

    A windmilling propeller (torque <= 0, power taken from the air) gives no positive thrust."""
    D = P[L.D_PROP]
    nn = max(n, 1.0)
    J = V / (nn * D)
    ct = P[L.CT0] + P[L.CT1] * J + P[L.CT2] * J * J
    cq = P[L.CQ0] + P[L.CQ1] * J + P[L.CQ2] * J * J
    if cq <= 0.0:
        ct = min(ct, 0.0)
    return rho * n * n * D**4 * ct, rho * n * n * D**5 * cq


@njit(cache=True)
def motor_accel(n: float, thr: float, Q: float, P: Arr) -> float:
    """Propeller speed derivative [rev/s^2]: DC motor at ``thr * V_max`` against torque ``Q``.

    Motor current ``i = (V_in - K_Q Omega)/R`` (no regeneration: ``i >= 0``), shaft torque
    ``K_Q (i - i0)``, rotor inertia ``J_rotor``."""
    omega = 2.0 * math.pi * n
    v_in = min(max(thr, 0.0), 1.0) * P[L.V_MAX]
    i = max((v_in - P[L.KQ] * omega) / P[L.R_MOTOR], 0.0)
    tm = P[L.KQ] * (i - P[L.I0]) if i > P[L.I0] else 0.0
    fr = P[L.KQ] * P[L.I0] * min(omega / 20.0, 1.0) if i <= P[L.I0] else 0.0
    return (tm - fr - Q) / P[L.J_ROTOR] / (2.0 * math.pi)


@njit(cache=True)
def throttle_for_speed(n: float, Q: float, P: Arr) -> float:
    """Throttle that holds propeller speed ``n`` [rev/s] against torque ``Q`` (inverse motor)."""
    i = Q / P[L.KQ] + P[L.I0]
    v_in = i * P[L.R_MOTOR] + P[L.KQ] * 2.0 * math.pi * n
    return v_in / P[L.V_MAX]


@njit(cache=True)
def actuator_rates(a: Arr, u: Arr, V: float, rho: float, Q: float, P: Arr, adot: Arr) -> None:
    """Fill ``adot`` (shape (4,)): motor dynamics for ``a[0]``, servo lag with rate limit.

    Servo target ``defl_max * clip(u, -1, 1) + offset`` (the truth offsets ``off_1..3``)."""
    adot[0] = motor_accel(a[0], u[0], Q, P)
    ns = 2 if P[L.DELTA_WING] > 0.5 else 3
    rl = P[L.RATE_SERVO]
    for k in range(1, 4):
        if k > ns:
            adot[k] = 0.0
            continue
        tgt = P[L.DEFL_MAX] * min(max(u[k], -1.0), 1.0) + P[L.OFF_1 + k - 1]
        r = (tgt - a[k]) / P[L.TAU_SERVO]
        adot[k] = min(max(r, -rl), rl)


@njit(cache=True)
def aero_coefficients(
    alpha: float, beta: float, pt: float, qt: float, rt: float, da: float, de: float, dr: float,
    P: Arr, out: Arr,
) -> None:  # fmt: skip
    """Non-dimensional truth coefficients into ``out`` (shape (6,)):
    ``[C_D, C_Y, C_L, C_l, C_m, C_n]`` for angles [rad], non-dimensional rates ``pt, qt, rt``
    (b p/2V, c q/2V, b r/2V) and deflections [rad]."""
    sg = stall_sigma(alpha, P[L.M_BLEND], P[L.ALPHA0])
    cl_lin = P[L.CL0] + P[L.CLA] * alpha
    sa, ca = math.sin(alpha), math.cos(alpha)
    plate = 2.0 * math.copysign(1.0, alpha) * sa * sa * ca
    cl = (1.0 - sg) * cl_lin + sg * plate + P[L.CLQ] * qt + P[L.CLDE] * de
    cd_att = P[L.CD0] + P[L.CDA] * alpha + P[L.K_IND] * cl_lin * cl_lin
    cd = (1.0 - sg) * cd_att + sg * 2.0 * sa * sa + P[L.CDQ] * qt
    cd += P[L.CDDE] * abs(de) + P[L.CDDA] * abs(da) + P[L.CDDR] * abs(dr) + P[L.CDB2] * beta * beta
    out[0] = cd
    out[1] = (
        P[L.CY0] + P[L.CYB] * beta + P[L.CYP] * pt + P[L.CYR] * rt + P[L.CYDA] * da
        + P[L.CYDR] * dr
    )  # fmt: skip
    out[2] = cl
    out[3] = (
        P[L.CLL0] + P[L.CLLB] * beta + P[L.CLLP] * pt + P[L.CLLR] * rt + P[L.CLLDA] * da
        + P[L.CLLDR] * dr
    )  # fmt: skip
    out[4] = P[L.CM0] + P[L.CMA] * alpha + P[L.CMQ] * qt + P[L.CMDE] * de
    out[5] = (
        P[L.CN0] + P[L.CNB] * beta + P[L.CNP] * pt + P[L.CNR] * rt + P[L.CNDA] * da
        + P[L.CNDR] * dr
    )  # fmt: skip


@njit(cache=True)
def air_data(V_b: Arr) -> tuple[float, float, float]:
    """Airspeed [m/s], alpha, beta [rad] of the air-relative body velocity (conventions)."""
    V = math.sqrt(V_b[0] ** 2 + V_b[1] ** 2 + V_b[2] ** 2)
    Vs = max(V, 1.0)
    alpha = math.atan2(V_b[2], V_b[0])
    beta = math.asin(min(max(V_b[1] / Vs, -1.0), 1.0))
    return V, alpha, beta


@njit(cache=True)
def forces_moments(
    V_b: Arr, omega_b: Arr, a: Arr, rho: float, P: Arr, F_b: Arr, M_b: Arr
) -> tuple[float, float]:
    """Total body force [N] (aero + thrust) into ``F_b`` and moment [N m] into ``M_b``.

    Returns (thrust [N], propeller torque [N m]). The propeller reaction torque ``-Q`` acts
    about body x."""
    V, alpha, beta = air_data(V_b)
    Vs = max(V, 1.0)
    b, c, S = P[L.B_SPAN], P[L.C_CHORD], P[L.S_REF]
    pt = b * omega_b[0] / (2.0 * Vs)
    qt = c * omega_b[1] / (2.0 * Vs)
    rt = b * omega_b[2] / (2.0 * Vs)
    da, de, dr = surfaces(a, P)
    co = np.empty(6)
    aero_coefficients(alpha, beta, pt, qt, rt, da, de, dr, P, co)
    qs = 0.5 * rho * V * V * S
    fx, fy, fz = -qs * co[0], qs * co[1], -qs * co[2]
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    # F_b = R_bw^T F_w, R_bw = R_beta R_alpha (eq. (8))
    T, Q = prop_thrust_torque(a[0], V, rho, P)
    F_b[0] = ca * cb * fx - ca * sb * fy - sa * fz + T
    F_b[1] = sb * fx + cb * fy
    F_b[2] = sa * cb * fx - sa * sb * fy + ca * fz
    M_b[0] = qs * b * co[3] - Q
    M_b[1] = qs * c * co[4]
    M_b[2] = qs * b * co[5]
    return T, Q
