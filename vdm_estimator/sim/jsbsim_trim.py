"""Trimmed cruise of a JSBSim model, solved by us with its 6-DoF state held.

JSBSim's own ``do_simple_trim`` steps the propeller by a fixed 0.5 s, which diverges on the tiny
rotor inertias of small electric propellers. Here the 6-DoF integrators are switched off (state
held, FCS and engine still integrating at the flight's step), so each evaluation sets the state
through JSBSim's initial conditions, lets the actuators and the propeller speed settle, and reads
the body accelerations; a damped Gauss-Newton (:func:`newton`) drives them to zero over
``z = [alpha, theta, throttle, elevator, aileron, rudder | beta, phi]`` (conventional: beta = 0;
delta wing: no rudder, beta free), level flight through the air mass at a given airspeed and
heading, as :func:`vdm_estimator.sim.trim.trim` does for our own engine.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from shared.rotations import quat_to_dcm
from vdm_estimator.sim.jsbsim_controls import Controls, set_integrators
from vdm_estimator.sim.jsbsim_frames import FT, WIND_PROPS, quat_from_euler_one

SETTLE_MIN_S, SETTLE_MAX_S = 0.3, 6.0  # held-state settling per evaluation [s]
RPM_TOL = 0.02  # [rev/min per 0.1 s] propeller speed settled
RESIDUAL_TOL = 2e-3  # [m/s^2] and [0.1 rad/s^2]
ACCELS = (
    "accelerations/udot-ft_sec2", "accelerations/vdot-ft_sec2", "accelerations/wdot-ft_sec2",
    "accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2",
)  # fmt: skip


class JsbsimTrimError(RuntimeError):
    """No trimmed flight found for the JSBSim model."""


@dataclass(frozen=True)
class JsbsimTrim:
    """A trim point: angles [rad], our commands ``u`` (4,), airspeed [m/s], residual."""

    alpha: float
    beta: float
    theta: float
    phi: float
    psi: float
    u: np.ndarray
    airspeed: float
    residual: float


def set_state(fdm: Any, lla: np.ndarray, euler: tuple[float, float, float], v_n: np.ndarray,
              w_n: np.ndarray) -> None:  # fmt: skip
    """Initialise the FDM at position ``lla`` [rad, rad, m], Euler angles [rad], ground velocity
    ``v_n`` and wind ``w_n`` [m/s] (NED), body rates zero. The wind is written after
    ``run_ic`` (JSBSim's initial conditions derive the wind from the speeds last set), so it
    acts from the next ``run()`` on."""
    fdm["ic/lat-geod-rad"], fdm["ic/long-gc-rad"] = float(lla[0]), float(lla[1])
    fdm["ic/h-sl-ft"] = float(lla[2]) / FT  # JSBSim 1.3: sea level = WGS84 ellipsoid
    fdm["ic/phi-rad"], fdm["ic/theta-rad"], fdm["ic/psi-true-rad"] = euler
    for k, v in zip(("vn", "ve", "vd"), v_n, strict=True):
        fdm[f"ic/{k}-fps"] = float(v) / FT
    for k in ("p", "q", "r"):
        fdm[f"ic/{k}-rad_sec"] = 0.0
    fdm.run_ic()
    for p, v in zip(WIND_PROPS, w_n, strict=True):
        fdm[p] = float(v) / FT


def settle(fdm: Any, rpm_prop: str, dt: float) -> None:
    """Run with the state held until the propeller speed stops changing."""
    n_min, n_chk = max(1, int(SETTLE_MIN_S / dt)), max(1, int(0.1 / dt))
    for _ in range(n_min):
        fdm.run()
    last = fdm[rpm_prop]
    for _ in range(int((SETTLE_MAX_S - SETTLE_MIN_S) / 0.1)):
        for _ in range(n_chk):
            fdm.run()
        rpm = fdm[rpm_prop]
        if abs(rpm - last) < RPM_TOL:
            return
        last = rpm


Euler = tuple[float, float, float]


def _velocities(
    z: np.ndarray, kind: str, V: float, psi: float, w_n: np.ndarray
) -> tuple[Euler, np.ndarray, float]:
    alpha, theta, _, _, _, e6, phi = (float(v) for v in z)
    beta = e6 if kind == "delta" else 0.0
    R = quat_to_dcm(quat_from_euler_one(phi, theta, psi))
    V_b = V * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                        math.sin(alpha) * math.cos(beta)])  # fmt: skip
    air_n = R @ V_b
    return (phi, theta, psi), air_n + w_n, float(air_n[2])


def _commands(z: np.ndarray, kind: str) -> np.ndarray:
    _, _, thr, ue, ua, e6, _ = (float(v) for v in z)
    if kind == "delta":
        return np.array([thr, ue + ua, ue - ua, 0.0])
    return np.array([thr, ua, ue, e6])


def newton(
    res: Callable[[np.ndarray], np.ndarray],
    z0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    step: float = 1e-3,
    iters: int = 25,
) -> np.ndarray:
    """Damped Gauss-Newton on ``res`` (forward-difference Jacobian of ``step``) within
    ``[lo, hi]``. The held-state evaluations carry the propeller speed from one to the next,
    so each starts close to its own equilibrium; a plain loop keeps their order predictable
    (scipy's trust-region solvers stalled on it)."""
    z = z0.copy()
    r = res(z)
    for _ in range(2):  # bring the propeller near its speed first
        r = res(z)
    for _ in range(iters):
        if float(np.max(np.abs(r))) < 0.1 * RESIDUAL_TOL:
            break
        J = np.empty((len(r), len(z)))
        for j in range(len(z)):
            zj = z.copy()
            zj[j] += step
            J[:, j] = (res(zj) - r) / step
        dz = np.linalg.lstsq(J, -r, rcond=None)[0]
        for lam in (1.0, 0.5, 0.25, 0.1):
            zn = np.clip(z + lam * dz, lo, hi)
            rn = res(zn)
            if float(rn @ rn) < float(r @ r):
                z, r = zn, rn
                break
        else:
            break
    return z


def trim(fdm: Any, controls: Controls, V: float, lla: np.ndarray, psi: float,
         w_n: np.ndarray, dt: float) -> JsbsimTrim:  # fmt: skip
    """Trim in level, constant-heading flight at airspeed ``V`` [m/s]; the FDM is left at the
    trim state with the propeller settled and its integrators set to rectangular Euler."""
    ac = controls.aircraft
    set_integrators(fdm, frozen=True)

    def res(z: np.ndarray) -> np.ndarray:
        euler, v_n, vd_air = _velocities(z, ac.kind, V, psi, w_n)
        controls.apply(fdm, _commands(z, ac.kind))
        set_state(fdm, lla, euler, v_n, w_n)
        settle(fdm, ac.propeller_rpm, dt)
        a = np.array([fdm[p] for p in ACCELS])
        return np.concatenate([a[:3] * FT, 10.0 * a[3:], [vd_air]])

    z0 = np.array([0.05, 0.05, 0.5, 0.0, 0.0, 0.0, 0.0])
    lo = np.array([-0.2, -0.5, 0.0, -1.0, -1.0, -1.0 if ac.kind != "delta" else -0.3, -0.5])
    hi = np.array([0.35, 0.5, 1.0, 1.0, 1.0, 1.0 if ac.kind != "delta" else 0.3, 0.5])
    z = newton(res, z0, lo, hi)
    r = float(np.max(np.abs(res(z))))
    u = _commands(z, ac.kind)
    set_integrators(fdm, frozen=False)
    if r > RESIDUAL_TOL or not 0.0 < u[0] < 1.0:
        raise JsbsimTrimError(
            f"{ac.model}: no trim at V={V} m/s h={lla[2]:.0f} m (residual {r:.2e}, "
            f"u={np.round(u, 3).tolist()}, alpha={z[0]:.3f} rad)"
        )
    alpha, theta, _, _, _, e6, phi = (float(v) for v in z)
    beta = e6 if ac.kind == "delta" else 0.0
    return JsbsimTrim(alpha, beta, theta, phi, psi, u, V, r)
