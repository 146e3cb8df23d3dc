"""A small synthetic flight for tests and the benchmark: the platform's own VDM as the truth.

The truth state is integrated with RK4 at the filter period, driven by a simple autopilot (speed
PI on throttle, altitude/pitch and bank/roll PD loops, yaw damper) flying gentle S-turns in a
constant wind (the mean-wind state equal to it, so the gust model keeps it); sensors are the
generated observations plus white noise and constant IMU biases.
This is *not* the evaluation simulator (``vdm_estimator/sim``): it only needs to be cheap,
deterministic and consistent with the filter's model, so filter behaviour (back-propagation,
outages, reduction, NEES) can be tested in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared import keys
from shared.messages import ControlCommand, GnssPos, GnssVel, ImuSample, Message
from shared.rotations import euler_from_quat, quat_from_euler
from vdm_estimator.core.model import Arr
from vdm_estimator.platforms.base import VdmPlatform

HOME = (math.radians(46.52), math.radians(6.63), 600.0)


@dataclass(frozen=True)
class SyntheticFlight:
    """Messages ``(key suffix, t_ns, msg)`` in time order and the truth at every filter period."""

    messages: list[tuple[str, int, Message]]
    t_ns: npt.NDArray[np.int64]  # (K,)
    x: Arr  # (K, n_x) truth states of the full layout
    u: Arr  # (K, n_u) commands applied from t_ns[k] to t_ns[k+1]
    bias_f: Arr
    bias_w: Arr


def _autopilot(pl: VdmPlatform, x: Arr, t: float, V0: float, h0: float, integ: list[float]) -> Arr:
    L = pl.layout
    v, q, w = x[L.sx("vel")], x[L.sx("quat")], x[L.sx("omega")]
    V = float(np.linalg.norm(v - x[L.sx("wind")]))
    roll, pitch, _ = euler_from_quat(q)
    h = float(x[L.sx("pos")][2])
    integ[0] += 0.01 * (V0 - V)
    integ[1] += 0.01 * (h0 - h)
    thr = min(1.0, max(0.0, 0.5 + 0.05 * (V0 - V) + 0.02 * integ[0]))
    pitch_c = 0.03 + min(0.1, max(-0.1, 0.01 * (h0 - h) + 0.001 * integ[1]))
    elev = -(4.0 * (pitch_c - pitch) - 0.5 * w[1])
    roll_c = math.radians(15.0) * math.sin(2.0 * math.pi * t / 40.0)
    ail = 0.6 * (roll_c - roll) - 0.1 * w[0]
    u = np.zeros(pl.n_u)
    u[0] = thr
    if pl.n_u == 4:  # conventional: aileron, elevator, rudder (yaw damper)
        u[1], u[2], u[3] = ail, elev, 0.3 * w[2]
    else:  # delta wing: elevons, delta_a = (L - R)/2, delta_e = (L + R)/2
        u[1], u[2] = elev + ail, elev - ail
    return np.clip(u, [0.0] + [-1.0] * (pl.n_u - 1), 1.0)


def simulate(
    pl: VdmPlatform,
    duration_s: float,
    seed: int = 0,
    wind_n: tuple[float, float, float] = (3.0, -2.0, 0.0),
    settle_s: float = 20.0,
    V0: float = 25.0,
    gnss_period_s: float = 0.2,
    t0_ns: int = 1_400_000_000 * 10**9,
) -> SyntheticFlight:
    """Fly ``settle_s`` (not recorded) then ``duration_s`` seconds; 100 Hz IMU and commands,
    GNSS position and velocity every ``gnss_period_s``. ``pl`` must be a full layout."""
    if pl.reduced:
        raise ValueError("simulate: needs the full layout (truth coefficients in the state)")
    rng = np.random.default_rng(seed)
    L, dt = pl.layout, pl.cfg.filter.period_s
    x = np.zeros(pl.n_x)
    x[L.sx("pos")] = HOME
    x[L.sx("quat")] = quat_from_euler(0.0, 0.03, 0.0)
    x[L.sx("vel")] = [V0 + wind_n[0], wind_n[1], 0.0]
    x[L.sx("wind")] = wind_n
    x[L.sx("wind_mean")] = wind_n[:2]  # the gust model decays to the mean: constant wind
    prior = {c.name: c.value for c in pl.cfg.coefficients}
    x[L.sx("coef")] = [prior[n] for n in pl.model.coef_names]
    x[L.sx("act")] = [
        float(a.target(0.6)) if i == 0 else 0.0 for i, a in enumerate(pl.cfg.actuators)
    ]
    bias_f = rng.normal(0.0, 0.02, 3)
    bias_w = rng.normal(0.0, 2e-4, 3)
    x[L.sx("bias_f")], x[L.sx("bias_w")] = bias_f, bias_w
    k = [np.zeros(pl.n_x) for _ in range(4)]
    integ = [0.0, 0.0]
    n_settle, n_rec = round(settle_s / dt), round(duration_s / dt)
    period_ns = round(dt * 1e9)
    xs, us, ts = np.zeros((n_rec, pl.n_x)), np.zeros((n_rec, pl.n_u)), np.zeros(n_rec, np.int64)
    for i in range(n_settle + n_rec):
        u = _autopilot(pl, x, i * dt, V0, HOME[2], integ)
        if i >= n_settle:
            j = i - n_settle
            xs[j], us[j], ts[j] = x, u, t0_ns + j * period_ns
        um = pl.model_commands(u)
        pl.f(x, um, k[0])
        pl.f(x + 0.5 * dt * k[0], um, k[1])
        pl.f(x + 0.5 * dt * k[1], um, k[2])
        pl.f(x + dt * k[2], um, k[3])
        x = x + dt / 6.0 * (k[0] + 2 * k[1] + 2 * k[2] + k[3])
        x[L.sx("quat")] /= np.linalg.norm(x[L.sx("quat")])
    return SyntheticFlight(_sensors(pl, xs, us, ts, gnss_period_s, rng), ts, xs, us, bias_f, bias_w)


def _sensors(
    pl: VdmPlatform,
    xs: Arr,
    us: Arr,
    ts: npt.NDArray[np.int64],
    gnss_period_s: float,
    rng: np.random.Generator,
) -> list[tuple[str, int, Message]]:
    sig_f = pl.cfg.sensors["imu"].noise["sigma_f"][0] * 0.5
    sig_w = pl.cfg.sensors["imu"].noise["sigma_w"][0] * 0.5
    sp, sv = np.array([0.5, 0.5, 1.0]), np.array([0.03, 0.03, 0.06])
    h_imu, h_pos, h_vel = pl.model.h["imu"], pl.model.h["gnss_pos"], pl.model.h["gnss_vel"]
    out: list[tuple[str, int, Message]] = []
    z6, z6p, z3 = np.zeros(6), np.zeros(6), np.zeros(3)
    every = round(gnss_period_s / pl.cfg.filter.period_s)
    for j in range(len(ts)):
        t = int(ts[j])
        out.append((keys.CC, t, ControlCommand(t, "synthetic", tuple(float(v) for v in us[j]))))
        if j == 0:
            continue
        # the interval mean over (t_{j-1}, t_j], like a real IMU (trapezoid of the end points)
        h_imu(xs[j - 1], us[j - 1], pl.p, z6p)
        h_imu(xs[j], us[j - 1], pl.p, z6)
        z6 += z6p
        z6 *= 0.5
        f = z6[:3] + rng.normal(0, sig_f, 3)
        w = z6[3:] + rng.normal(0, sig_w, 3)
        out.append((keys.IMU, t, ImuSample(t, "synthetic", _t3(f), _t3(w), pl.cfg.filter.period_s)))
        if j % every == 0:
            h_pos(xs[j], us[j], pl.p, z3)
            dn = rng.normal(0.0, sp)
            m_n = 6.4e6
            lla = (z3[0] + dn[0] / m_n, z3[1] + dn[1] / (m_n * math.cos(z3[0])), z3[2] - dn[2])
            out.append((keys.GNSS_POS, t, GnssPos(t, "synthetic", _t3(np.array(lla)), _t3(sp))))
            h_vel(xs[j], us[j], pl.p, z3)
            out.append(
                (keys.GNSS_VEL, t, GnssVel(t, "synthetic", _t3(z3 + rng.normal(0, sv)), _t3(sv)))
            )
    return out


def _t3(v: Arr) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])
