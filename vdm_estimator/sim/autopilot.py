"""Autopilot (numba): path guidance, course/roll, altitude/pitch and airspeed/throttle loops.

Guidance is Beard & McLain's vector field for straight lines and orbits; legs come from
:mod:`vdm_estimator.sim.missions` (rows with the ``L_*`` layout). Inner loops are PID on truth
states (the simulated autopilot has its own, perfect, state estimate). Excitation signals
(doublets, multisines, throttle steps) are added to the commands on legs that ask for them.
Outputs normalised commands ``u`` (docs/conventions.md): conventional
``[throttle, aileron, elevator, rudder]``, delta wing ``[throttle, elevon_L, elevon_R, 0]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.dynamics import dcm, radii_nb

Arr = np.ndarray
G0 = 9.81
# autopilot memory s (NS_AP,)
S_LEG, S_LEG_T0, S_GAM, S_SWEPT, S_INT_CHI, S_INT_H, S_INT_V, S_HCMD, S_INIT = range(9)
NS_AP = 9


@njit(cache=True)
def wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def clip(v: float, lo: float, hi: float) -> float:
    """v limited to [lo, hi]."""
    return min(max(v, lo), hi)


@njit(cache=True)
def excitation(kind: float, amp: float, period: float, t: float, e: Arr) -> None:
    """Excitation added to ``e = [thr, aileron, elevator, rudder]`` at leg time ``t`` [s]."""
    e[:] = 0.0
    if kind == L.EXC_DOUBLETS:
        ph = t % period
        for j, axis in enumerate((2, 1, 3)):
            t0 = j * period / 3.0
            if t0 <= ph < t0 + 0.7:
                e[axis] = amp
            elif t0 + 0.7 <= ph < t0 + 1.4:
                e[axis] = -amp
    elif kind == L.EXC_MULTISINE:
        w = 2.0 * math.pi
        e[2] = amp * (math.sin(w * 0.31 * t) + 0.5 * math.sin(w * 0.83 * t + 1.0))
        e[1] = amp * (math.sin(w * 0.47 * t + 2.0) + 0.5 * math.sin(w * 1.13 * t + 0.3))
        e[3] = amp * (math.sin(w * 0.23 * t + 0.5) + 0.5 * math.sin(w * 0.71 * t + 2.5))
        e[0] = 0.5 * amp * math.sin(w * 0.11 * t + 1.7)
    elif kind == L.EXC_THROTTLE:
        e[0] = amp if math.sin(2.0 * math.pi * t / period) >= 0.0 else -amp


@njit(cache=True)
def guidance(x: Arr, t: float, AP: Arr, legs: Arr, s: Arr, Vg: float) -> tuple[float, float]:
    """Commanded course [rad] and roll feed-forward [rad]; advances the leg in ``s``."""
    lat0, lon0, h0 = AP[L.A_LAT0], AP[L.A_LON0], AP[L.A_H0]
    M, N = radii_nb(lat0)
    pn = (x[0] - lat0) * (M + h0)
    pe = (x[1] - lon0) * (N + h0) * math.cos(lat0)
    row = legs[int(s[S_LEG])]
    t_leg = t - s[S_LEG_T0]
    done = row[L.L_DUR] > 0.0 and t_leg >= row[L.L_DUR]
    phi_ff = 0.0
    if row[L.L_TYPE] == L.LEG_LINE:
        dn, de = row[L.L_N1] - row[L.L_N0], row[L.L_E1] - row[L.L_E0]
        lg = max(math.hypot(dn, de), 1.0)
        chi_q = math.atan2(de, dn)
        along = ((pn - row[L.L_N0]) * dn + (pe - row[L.L_E0]) * de) / lg
        e_py = -math.sin(chi_q) * (pn - row[L.L_N0]) + math.cos(chi_q) * (pe - row[L.L_E0])
        chi_c = chi_q - AP[L.A_CHI_INF] * 2.0 / math.pi * math.atan(AP[L.A_K_PATH] * e_py)
        done = done or along >= lg
    else:
        dn, de = pn - row[L.L_N0], pe - row[L.L_E0]
        d = math.hypot(dn, de)
        gam = math.atan2(de, dn)
        lam, R = row[L.L_DIR], row[L.L_R]
        chi_c = gam + lam * (math.pi / 2.0 + math.atan(AP[L.A_K_ORBIT] * (d - R) / R))
        if s[S_INIT] > 0.5:
            s[S_SWEPT] += lam * wrap(gam - s[S_GAM])
        s[S_GAM] = gam
        s[S_INIT] = 1.0
        if d < 2.0 * R:
            phi_ff = lam * math.atan(Vg * Vg / (G0 * R))
        done = done or (row[L.L_SWEEP] > 0.0 and s[S_SWEPT] >= row[L.L_SWEEP])
    if done:
        nxt = int(s[S_LEG]) + 1
        s[S_LEG] = nxt if nxt < legs.shape[0] else AP[L.A_LOOP_LEG]
        s[S_LEG_T0] = t
        s[S_SWEPT] = 0.0
        s[S_INIT] = 0.0
    return chi_c, phi_ff


@njit(cache=True)
def autopilot_step(x: Arr, t: float, w_n: Arr, P: Arr, AP: Arr, legs: Arr, s: Arr,
                   dt: float, u: Arr) -> None:  # fmt: skip
    """One autopilot tick at time ``t`` [s] (period ``dt``): fills ``u`` (4,), updates ``s``."""
    R = np.empty((3, 3))
    dcm(x[L.X_Q : L.X_Q + 4], R)
    phi = math.atan2(R[2, 1], R[2, 2])
    theta = -math.asin(clip(R[2, 0], -1.0, 1.0))
    v = x[L.X_V : L.X_V + 3]
    w = x[L.X_W : L.X_W + 3]
    V_b = R.T @ (v - w_n)
    V = max(math.sqrt(V_b @ V_b), 1.0)
    beta = math.asin(clip(V_b[1] / V, -1.0, 1.0))
    chi = math.atan2(v[1], v[0])
    Vg = math.hypot(v[0], v[1])
    row = legs[int(s[S_LEG])]
    chi_c, phi_ff = guidance(x, t, AP, legs, s, Vg)
    row = legs[int(s[S_LEG])]
    # course -> roll
    e_chi = wrap(chi_c - chi)
    if AP[L.A_KI_CHI] > 0.0:
        s[S_INT_CHI] = clip(s[S_INT_CHI] + e_chi * dt, -0.2 / AP[L.A_KI_CHI], 0.2 / AP[L.A_KI_CHI])
    pm = AP[L.A_PHI_MAX]
    phi_c = clip(AP[L.A_K_CHI] * e_chi + AP[L.A_KI_CHI] * s[S_INT_CHI] + phi_ff, -pm, pm)
    u_a = AP[L.A_A_TRIM] + AP[L.A_K_PHI] * (phi_c - phi) - AP[L.A_K_P] * w[0]
    r_ref = G0 / V * math.sin(phi) * math.cos(theta)
    u_r = AP[L.A_R_TRIM] + AP[L.A_K_R] * (w[2] - r_ref) - AP[L.A_K_BETA] * beta
    # altitude -> pitch (rate-limited altitude command)
    step = AP[L.A_CLIMB_RATE] * dt
    s[S_HCMD] += clip(row[L.L_H] - s[S_HCMD], -step, step)
    e_h = s[S_HCMD] - x[2]
    if AP[L.A_KI_H] > 0.0:
        s[S_INT_H] = clip(s[S_INT_H] + e_h * dt, -0.1 / AP[L.A_KI_H], 0.1 / AP[L.A_KI_H])
    tm = AP[L.A_THETA_MAX]
    turn = AP[L.A_K_TURN] * (1.0 / max(math.cos(phi), 0.5) - 1.0)
    th_c = clip(AP[L.A_THETA_TRIM] + AP[L.A_K_H] * e_h + AP[L.A_KI_H] * s[S_INT_H] + turn, -tm, tm)
    u_e = AP[L.A_E_TRIM] - AP[L.A_K_THETA] * (th_c - theta) + AP[L.A_K_Q] * w[1]
    # airspeed -> throttle
    e_v = row[L.L_V] - V
    if AP[L.A_KI_V] > 0.0:
        s[S_INT_V] = clip(s[S_INT_V] + e_v * dt, -0.4 / AP[L.A_KI_V], 0.4 / AP[L.A_KI_V])
    thr = AP[L.A_THR_TRIM] + AP[L.A_K_V] * e_v + AP[L.A_KI_V] * s[S_INT_V]
    e = np.zeros(4)
    excitation(row[L.L_EXC], row[L.L_EXC_AMP], row[L.L_EXC_PERIOD], t - s[S_LEG_T0], e)
    u[0] = clip(thr + e[0], 0.0, 1.0)
    if P[L.DELTA_WING] > 0.5:
        ua, ue = u_a + e[1], u_e + e[2]
        u[1] = clip(ue + ua, -1.0, 1.0)
        u[2] = clip(ue - ua, -1.0, 1.0)
        u[3] = 0.0
    else:
        u[1] = clip(u_a + e[1], -1.0, 1.0)
        u[2] = clip(u_e + e[2], -1.0, 1.0)
        u[3] = clip(u_r + e[3], -1.0, 1.0)
