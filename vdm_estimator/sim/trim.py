"""Trimmed cruise and the truth values of the VDM coefficients at the trim point.

:func:`trim` solves straight, wings-level (constant heading) flight at a given airspeed relative
to the air mass. :func:`vdm_truth_coefficients` least-squares fits the VDM's functional form
(VDMNav eq. (9)-(15), or (21)-(26) for the delta wing) to the truth model over a box of states
around the trim point: these are the values an identification should recover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from shared import earth
from shared.rotations import quat_from_euler, quat_to_dcm
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.config import TruthModel
from vdm_estimator.sim.dynamics import derivative
from vdm_estimator.sim.truth_model import (
    aero_coefficients,
    air_density,
    motor_accel,
    prop_thrust_torque,
    throttle_for_speed,
)


class TrimError(RuntimeError):
    """No trimmed flight found."""


@dataclass(frozen=True)
class Trim:
    """A trim point: state ``x`` (NX,), commands ``u`` (4,), angles [rad], speed [rev/s]."""

    x: np.ndarray
    u: np.ndarray
    alpha: float
    beta: float
    theta: float
    phi: float
    n: float
    da: float
    de: float
    dr: float
    airspeed: float


def _build(z: np.ndarray, m: TruthModel, V: float, lla: np.ndarray, psi: float,
           w_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    P = m.P
    alpha, theta, n, de, da, e6, phi = z
    beta, dr = (e6, 0.0) if m.kind == "delta" else (0.0, e6)
    q = quat_from_euler(phi, theta, psi)
    R = quat_to_dcm(q)
    V_b = V * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                        math.sin(alpha) * math.cos(beta)])  # fmt: skip
    v_n = R @ V_b + w_n
    x = np.zeros(L.NX)
    x[0:3] = lla
    x[L.X_V : L.X_V + 3] = v_n
    x[L.X_Q : L.X_Q + 4] = q
    w_ie = earth.omega_ie_n(float(lla[0]))
    w_en = earth.omega_en_n(float(lla[0]), float(lla[2]), v_n)
    x[L.X_W : L.X_W + 3] = R.T @ (w_ie + w_en)
    a = np.array([n, de + da, de - da, 0.0]) if m.kind == "delta" else np.array([n, da, de, dr])
    x[L.X_A : L.X_A + 4] = a
    rho = air_density(float(lla[2]), P[L.RHO0])
    _, Q = prop_thrust_torque(n, V, rho, P)
    u = np.zeros(4)
    u[0] = throttle_for_speed(n, Q, P)
    ns = 2 if m.kind == "delta" else 3
    u[1 : ns + 1] = (a[1 : ns + 1] - P[L.OFF_1 : L.OFF_1 + ns]) / P[L.DEFL_MAX]
    return x, u


def trim(m: TruthModel, airspeed: float, lla: np.ndarray, psi: float,
         w_n: np.ndarray) -> Trim:  # fmt: skip
    """Trim ``m`` in level, constant-heading flight at ``airspeed`` [m/s] through the air.

    ``lla`` (3,) [rad, rad, m], heading ``psi`` [rad], wind ``w_n`` (3,) [m/s]."""
    n0 = 0.6 * m.param("V_max") / (m.param("KQ") * 2.0 * math.pi)
    xdot = np.zeros(L.NX)
    aux = np.zeros(12)

    def res(z: np.ndarray) -> np.ndarray:
        x, u = _build(z, m, airspeed, lla, psi, w_n)
        derivative(x, u, w_n, m.P, xdot, aux)
        R = quat_to_dcm(x[L.X_Q : L.X_Q + 4])
        vd = (x[L.X_V : L.X_V + 3] - w_n)[2]
        return np.concatenate([xdot[L.X_V : L.X_V + 3], 10.0 * aux[0:3], [vd],
                               [0.0 * R[0, 0]]])[:7]  # fmt: skip

    z0 = np.array([0.05, 0.05, n0, 0.0, 0.0, 0.0, 0.0])
    lo = np.array([-0.2, -0.5, 1.0, -0.6, -0.6, -0.3, -0.5])
    hi = np.array([0.35, 0.5, 5.0 * n0, 0.6, 0.6, 0.3, 0.5])
    sol = least_squares(res, z0, bounds=(lo, hi), xtol=1e-12, ftol=1e-12, gtol=1e-12)
    r = res(sol.x)
    x, u = _build(sol.x, m, airspeed, lla, psi, w_n)
    if float(np.max(np.abs(r))) > 1e-5 or not (0.0 < u[0] < 1.0) or np.any(np.abs(u[1:]) > 1.0):
        raise TrimError(
            f"{m.platform}: no trim at V={airspeed} m/s h={lla[2]:.0f} m "
            f"(residual {np.max(np.abs(r)):.2e}, u={np.round(u, 3).tolist()})"
        )
    alpha, theta, n, de, da, e6, phi = (float(v) for v in sol.x)
    beta, dr = (e6, 0.0) if m.kind == "delta" else (0.0, e6)
    return Trim(x, u, alpha, beta, theta, phi, n, da, de, dr, airspeed)


VDM_NAMES_CONV = (
    "C_FT1", "C_FT2", "C_FT3", "C_Fx1", "C_Fx_alpha", "C_Fx_alpha2", "C_Fx_beta2", "C_Fy1",
    "C_Fz1", "C_Fz_alpha", "C_Mx_da", "C_Mx_beta", "C_Mx_wx", "C_Mx_wz", "C_My1", "C_My_de",
    "C_My_wy", "C_My_alpha", "C_Mz_dr", "C_Mz_wz", "C_Mz_beta",
)  # fmt: skip
VDM_NAMES_DELTA = (
    "C_FT1", "C_FT2", "C_FT3", "C_Fx0", "C_Fx_alpha2", "C_Fy0", "C_Fy_beta", "C_Fz0",
    "C_Fz_alpha", "C_Mx0", "C_Mx_da", "C_My0", "C_My_de", "C_Mz_beta",
)  # fmt: skip


def _samples(m: TruthModel, tr: Trim, n_samples: int, seed: int) -> dict[str, np.ndarray]:
    """Truth non-dimensional forces/moments over a box around the trim point."""
    rng = np.random.default_rng(seed)
    P = m.P
    u = rng.uniform(-1.0, 1.0, (n_samples, 10))
    s: dict[str, np.ndarray] = {
        "alpha": tr.alpha + 0.06 * u[:, 0], "beta": tr.beta + 0.1 * u[:, 1],
        "p": 0.6 * u[:, 2], "q": 0.3 * u[:, 3], "r": 0.3 * u[:, 4],
        "da": tr.da + 0.1 * u[:, 5], "de": tr.de + 0.1 * u[:, 6],
        "dr": (tr.dr + 0.1 * u[:, 7]) if m.kind != "delta" else np.zeros(n_samples),
        "V": tr.airspeed * (1.0 + 0.15 * u[:, 8]), "n": tr.n * (1.0 + 0.2 * u[:, 9]),
    }  # fmt: skip
    b, c, D = P[L.B_SPAN], P[L.C_CHORD], P[L.D_PROP]
    s["pt"], s["qt"], s["rt"] = (
        b * s["p"] / (2 * s["V"]),
        c * s["q"] / (2 * s["V"]),
        b * s["r"] / (2 * s["V"]),
    )
    co = np.zeros((n_samples, 6))
    thr = np.zeros((n_samples, 2))
    rho = air_density(float(tr.x[2]), P[L.RHO0])
    out = np.zeros(6)
    for i in range(n_samples):
        aero_coefficients(s["alpha"][i], s["beta"][i], s["pt"][i], s["qt"][i], s["rt"][i],
                          s["da"][i], s["de"][i], s["dr"][i], P, out)  # fmt: skip
        co[i] = out
        thr[i] = prop_thrust_torque(s["n"][i], s["V"][i], rho, P)
    qs = 0.5 * rho * s["V"] ** 2 * P[L.S_REF]
    s["Fx"], s["Fy"], s["Fz"] = -co[:, 0], co[:, 1], -co[:, 2]
    s["Mx"] = co[:, 3] - thr[:, 1] / (qs * b)  # propeller reaction torque folded in
    s["My"], s["Mz"] = co[:, 4], co[:, 5]
    s["CT"] = thr[:, 0] / (rho * s["n"] ** 2 * D**4)
    s["J"] = s["V"] / (s["n"] * D)
    s["one"] = np.ones(n_samples)
    return s


def _fit(s: dict[str, np.ndarray], target: str, regressors: list[str]) -> np.ndarray:
    A = np.stack([s[r] for r in regressors], axis=1)
    return np.asarray(np.linalg.lstsq(A, s[target], rcond=None)[0])


def vdm_truth_coefficients(m: TruthModel, tr: Trim, n_samples: int = 3000,
                           seed: int = 0) -> dict[str, float]:  # fmt: skip
    """Least-squares values of the VDM coefficients (names as ``configs/<platform>.yaml``) that
    best reproduce the truth model around ``tr`` (box: alpha +/-0.06 rad, beta +/-0.1 rad,
    p 0.6, q 0.3, r 0.3 rad/s, surfaces +/-0.1 rad, V +/-15 %, n +/-20 %)."""
    s = _samples(m, tr, n_samples, seed)
    s["alpha2"], s["beta2"], s["J2"] = s["alpha"] ** 2, s["beta"] ** 2, s["J"] ** 2
    ct = _fit(s, "CT", ["one", "J", "J2"])
    if m.kind == "delta":
        vals = np.concatenate([
            ct, _fit(s, "Fx", ["one", "alpha2"]), _fit(s, "Fy", ["one", "beta"]),
            _fit(s, "Fz", ["one", "alpha"]), _fit(s, "Mx", ["one", "da"]),
            _fit(s, "My", ["one", "de"]), _fit(s, "Mz", ["beta"]),
        ])  # fmt: skip
        return dict(zip(VDM_NAMES_DELTA, (float(v) for v in vals), strict=True))
    vals = np.concatenate([
        ct, _fit(s, "Fx", ["one", "alpha", "alpha2", "beta2"]), _fit(s, "Fy", ["beta"]),
        _fit(s, "Fz", ["one", "alpha"]), _fit(s, "Mx", ["da", "beta", "pt", "rt"]),
        _fit(s, "My", ["one", "de", "qt", "alpha"]), _fit(s, "Mz", ["dr", "rt", "beta"]),
    ])  # fmt: skip
    return dict(zip(VDM_NAMES_CONV, (float(v) for v in vals), strict=True))


def _steady_speed(m: TruthModel, thr: float, V: float, rho: float) -> float:
    """Propeller speed [rev/s] where the motor at throttle ``thr`` balances the torque."""
    lo, hi = 1.0, 5.0 * m.param("V_max") / (m.param("KQ") * 2.0 * math.pi)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        _, Q = prop_thrust_torque(mid, V, rho, m.P)
        if motor_accel(mid, thr, Q, m.P) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def actuator_truth(m: TruthModel, tr: Trim) -> list[dict[str, float | str]]:
    """Truth actuators in the VDM's eq. (5) form ``a_dot = (gain u + offset - a) / tau``.

    Servos are exact (plus a rate limit). The motor is linearised at the trim airspeed: gain and
    offset fit steady speeds for throttle 0.3..0.9, tau = -1 / (d n_dot / d n) at trim."""
    rho = air_density(float(tr.x[2]), m.P[L.RHO0])
    thr = np.linspace(0.3, 0.9, 7)
    n_ss = np.array([_steady_speed(m, float(t), tr.airspeed, rho) for t in thr])
    gain, offset = np.polyfit(thr, n_ss, 1)
    eps = 1e-3 * tr.n

    def ndot(n: float) -> float:
        return float(motor_accel(n, tr.u[0], prop_thrust_torque(n, tr.airspeed, rho, m.P)[1], m.P))

    tau = -2.0 * eps / (ndot(tr.n + eps) - ndot(tr.n - eps))
    names = ("dL", "dR") if m.kind == "delta" else ("da", "de", "dr")
    out: list[dict[str, float | str]] = [
        {"name": "n", "tau": tau, "gain": float(gain), "offset": float(offset)}
    ]
    for k, name in enumerate(names):
        out.append({"name": name, "tau": m.param("tau_servo"), "gain": m.param("defl_max"),
                    "offset": m.param(f"off_{k + 1}"),
                    "rate_limit": m.param("rate_servo")})  # fmt: skip
    return out
