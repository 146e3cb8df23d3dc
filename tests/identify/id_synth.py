"""Synthetic identification flights generated from the VDM itself (eq. (4), (5), (8)-(15)).

Air data (V, alpha, beta), attitude and commands are prescribed smooth signals; the wind is
constant; the actuators follow eq. (5); the body rates are integrated from eq. (4) with the
model moments, so the IMU rates and the angular accelerations are consistent.  The specific
force is the model's (eq. (8)) plus the IMU lever-arm terms of eq. (17) and white noise.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vdm_estimator.config import PlatformConfig
from vdm_estimator.identify.preprocess import FlightInputs, quat_to_dcm_many
from vdm_estimator.identify.regressors import AirData, air_data, model_for, predict
from vdm_estimator.identify.solver import geometry

Arr = npt.NDArray[np.float64]


def _ms(t: Arr, rng: np.random.Generator, amp: float, periods: tuple[float, ...]) -> Arr:
    out = np.zeros_like(t)
    for p in periods:
        out += (
            amp
            / len(periods)
            * np.sin(2 * np.pi * t / (p * rng.uniform(0.8, 1.2)) + rng.uniform(0, 6.3))
        )
    return out


def _quat_from_euler(roll: Arr, pitch: Arr, yaw: Arr) -> Arr:
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=1)  # fmt: skip


def make_flight(
    cfg: PlatformConfig,
    duration_s: float = 120.0,
    seed: int = 1,
    wind: tuple[float, float, float] = (3.0, -2.0, 0.0),
    excite: float = 1.0,
    noise_f: float = 0.05,
    noise_w: float = 0.002,
    V0: float = 22.0,
    beta_excite: float = 1.0,
) -> FlightInputs:
    """A 100 Hz synthetic flight; ``excite`` scales every manoeuvre amplitude (0: none),
    ``beta_excite`` the sideslip alone (0: no sideslip at all)."""
    rng = np.random.default_rng(seed)
    dt = 0.01
    t = np.arange(0.0, duration_s, dt)
    model = model_for(cfg.kind)
    truth = {c.name: c.value for c in cfg.coefficients}
    geo = geometry(cfg)
    V = V0 + excite * _ms(t, rng, 5.0, (40.0, 17.0))
    alpha = 0.05 + excite * _ms(t, rng, 0.08, (9.0, 4.3, 2.1))
    beta = beta_excite * excite * _ms(t, rng, 0.08, (7.0, 3.1, 1.7))
    V_b = np.stack([V * np.cos(alpha) * np.cos(beta), V * np.sin(beta),
                    V * np.sin(alpha) * np.cos(beta)], axis=1)  # fmt: skip
    roll = excite * _ms(t, rng, 0.5, (30.0, 11.0))
    pitch = alpha - 0.03 + excite * _ms(t, rng, 0.1, (25.0,))
    yaw = 0.05 * excite * t + excite * _ms(t, rng, 1.0, (60.0,))
    q = _quat_from_euler(roll, pitch, yaw)
    R = quat_to_dcm_many(q)
    w_n = np.asarray(wind, float)
    v_n = np.einsum("nij,nj->ni", R, V_b) + w_n
    n_u = len(cfg.actuators)
    u = np.zeros((t.size, n_u))
    u[:, 0] = 0.6 + excite * _ms(t, rng, 0.3, (13.0, 5.0, 2.3))
    for j in range(1, n_u):
        u[:, j] = excite * _ms(t, rng, 0.25, (6.0, 2.7, 1.3, 0.7))
    if cfg.kind == "conventional":  # elevator trim against the static pitch moment
        u[:, 2] += (
            -(truth["C_My1"] + truth["C_My_alpha"] * 0.05)
            / truth["C_My_de"]
            / cfg.actuators[2].gain
        )
    else:
        trim = -truth["C_My0"] / truth["C_My_de"] / cfg.actuators[1].gain
        u[:, 1] += trim
        u[:, 2] += trim
    ad = air_data(V_b, cfg.rho)
    act, omega, omega_dot = _integrate(cfg, t, ad, u, truth)
    Fb = predict(model.build(ad, omega, act, geo), model, truth)["force"]
    r = np.asarray(cfg.r_bI)
    f_imu = Fb / cfg.mass + np.cross(omega_dot, r) + np.cross(omega, np.cross(omega, r))
    f_imu += rng.normal(0.0, noise_f, f_imu.shape)
    w_imu = omega + rng.normal(0.0, noise_w, omega.shape)
    return FlightInputs(
        t_imu=t, f_imu=f_imu, w_imu=w_imu, nav_t=t, v_n=v_n, q_nb=q, cmd_t=t, u=u,
        gnss_t=t[::20], act_ref=act, wind_ref=np.tile(w_n, (t.size, 1)),
        truth=truth, label=f"synthetic:{cfg.name}",
    )  # fmt: skip


def _integrate(
    cfg: PlatformConfig, t: Arr, ad: AirData, u: Arr, truth: dict[str, float]
) -> tuple[Arr, Arr, Arr]:
    """Actuators (eq. (5)) and rates (eq. (4)) integrated in 2 ms substeps.  The delta wing's
    VDM has no rate damping, so its logged elevon commands include a rate feedback (as an
    autopilot's would); ``u`` is modified in place."""
    model, geo = model_for(cfg.kind), geometry(cfg)
    dt, sub = float(t[1] - t[0]), 5
    inertia = np.array(cfg.inertia)
    inv_i = np.linalg.inv(inertia)
    n_act = len(cfg.actuators)
    tau = np.array([a.tau for a in cfg.actuators])
    gain = np.array([a.gain for a in cfg.actuators])
    off = np.array([a.offset for a in cfg.actuators])
    e = np.exp(-dt / sub / tau)
    a = gain * u[0] + off
    w = np.zeros(3)
    act, omega, omega_dot = np.zeros((t.size, n_act)), np.zeros((t.size, 3)), np.zeros((t.size, 3))
    # Moments are affine in (actuator states, rates): M = M0 + B a + D w, per sample.
    zero_a = np.zeros((t.size, n_act))
    zero_w = np.zeros((t.size, 3))

    def mom(av: Arr, wv: Arr) -> Arr:
        m = predict(model.build(ad, wv, av, geo), model, truth)
        return np.stack([m["Mx"], m["My"], m["Mz"]], axis=1)

    M0 = mom(zero_a, zero_w)
    B = np.stack([mom(zero_a + np.eye(n_act)[j], zero_w) - M0 for j in range(1, n_act)], axis=2)
    Dm = np.stack([mom(zero_a, zero_w + np.eye(3)[j]) - M0 for j in range(3)], axis=2)
    for k in range(t.size):
        if cfg.kind == "delta":
            u[k, 1] += -0.3 * w[0] + 0.3 * w[1]
            u[k, 2] += 0.3 * w[0] + 0.3 * w[1]
        target = gain * u[k] + off
        for i in range(sub):
            wd = inv_i @ (M0[k] + B[k] @ a[1:] + Dm[k] @ w - np.cross(w, inertia @ w))
            if i == 0:
                act[k], omega[k], omega_dot[k] = a, w, wd
            w = w + wd * dt / sub
            a = target + (a - target) * e
    return act, omega, omega_dot
