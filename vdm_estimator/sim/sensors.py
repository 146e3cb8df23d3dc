"""Sensor models, vectorised over the stored truth (rows of the ``ST_*`` layout at the IMU rate).

- IMU (:func:`imu_samples`): averages of the specific force at the IMU lever arm and of
  ``omega_ib^b`` over each sample interval (exact integrals from the RK4 state), plus turn-on
  bias, Gauss-Markov bias instability, bias random walk, white noise (ARW / VRW), scale factor
  and vibration (broadband + aliased blade-passing tone, growing with (n / n_trim)^2).
- GNSS (:func:`gnss_samples`): antenna position (lever arm ``r_bG``, VDMNav eq. (19)) and
  velocity (eq. (20)) with Gauss-Markov + white errors and a variable latency (arrival times can
  be out of order).
- Barometer, pitot airspeed (along body x at ``r_bP``), propeller RPM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import lfilter

from shared import earth
from shared.rotations import quat_to_dcm_many
from vdm_estimator.sim import layout as L  # noqa: N812

DEG = math.pi / 180.0
MG = 9.80665e-3


def gauss_markov(n: int, sigma: np.ndarray, tau: float, dt: float,
                 rng: np.random.Generator) -> np.ndarray:  # fmt: skip
    """Stationary first-order Gauss-Markov sequences, shape (n, len(sigma))."""
    sigma = np.atleast_1d(np.asarray(sigma, dtype=float))
    phi = math.exp(-dt / tau)
    w = rng.standard_normal((n, len(sigma)))
    out = np.empty((n, len(sigma)))
    for j, s in enumerate(sigma):
        zi = np.array([phi * s * rng.standard_normal()])
        out[:, j] = lfilter([s * math.sqrt(1.0 - phi * phi)], [1.0, -phi], w[:, j], zi=zi)[0]
    return out


@dataclass(frozen=True)
class ImuErrors:
    """The drawn IMU error realisation (for tests and the flight's metadata)."""

    bias_f: np.ndarray  # (N, 3) total accelerometer bias [m/s^2]
    bias_w: np.ndarray  # (N, 3) total gyro bias [rad/s]
    sf_f: np.ndarray  # (3,) scale factor errors [-]
    sf_w: np.ndarray  # (3,)
    sigma_white_f: float  # white noise 1-sigma per sample [m/s^2]
    sigma_white_w: float  # [rad/s]


def imu_errors(n: int, dt: float, cfg: dict[str, Any], rng: np.random.Generator) -> ImuErrors:
    """Draw the IMU error processes for ``n`` samples of period ``dt`` [s]."""
    g, a = cfg["gyro"], cfg["accel"]
    bw = (
        rng.standard_normal(3) * g["turn_on_sigma_deg_per_h"] * DEG / 3600.0
        + gauss_markov(n, np.full(3, g["bias_instability_deg_per_h"] * DEG / 3600.0),
                       g["bias_tau_s"], dt, rng)
        + np.cumsum(rng.standard_normal((n, 3)), axis=0)
        * (g["rate_random_walk_deg_per_h_per_sqrt_h"] * DEG / 3600.0 / 60.0 * math.sqrt(dt))
    )  # fmt: skip
    bf = (
        rng.standard_normal(3) * a["turn_on_sigma_mg"] * MG
        + gauss_markov(n, np.full(3, a["bias_instability_mg"] * MG), a["bias_tau_s"], dt, rng)
        + np.cumsum(rng.standard_normal((n, 3)), axis=0)
        * (a["random_walk_mg_per_sqrt_h"] * MG / 60.0 * math.sqrt(dt))
    )
    return ImuErrors(
        bias_f=bf,
        bias_w=bw,
        sf_f=rng.standard_normal(3) * a["scale_factor_sigma_ppm"] * 1e-6,
        sf_w=rng.standard_normal(3) * g["scale_factor_sigma_ppm"] * 1e-6,
        sigma_white_f=a["vrw_m_per_s_per_sqrt_h"] / 60.0 / math.sqrt(dt),
        sigma_white_w=g["arw_deg_per_sqrt_h"] * DEG / 60.0 / math.sqrt(dt),
    )


def imu_truth(store: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Error-free IMU samples 1..N-1 of the stored rows: (f_b (N-1, 3), omega_b (N-1, 3)),
    each the average over the interval ending at its row."""
    sf = store[:, L.ST_X + L.X_SF : L.ST_X + L.X_SF + 3]
    sw = store[:, L.ST_X + L.X_SW : L.ST_X + L.X_SW + 3]
    return np.diff(sf, axis=0) / dt, np.diff(sw, axis=0) / dt


def imu_samples(store: np.ndarray, dt: float, cfg: dict[str, Any], n_trim: float,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, ImuErrors]:  # fmt: skip
    """Measured IMU samples for rows 1..N-1: (f (N-1, 3) [m/s^2], omega (N-1, 3) [rad/s],
    errors)."""
    f, w = imu_truth(store, dt)
    n = len(f)
    err = imu_errors(n, dt, cfg, rng)
    vib = cfg["vibration"]
    prop = store[1:, L.ST_X + L.X_A]
    scale = (prop / max(n_trim, 1.0)) ** 2
    phase = 2.0 * math.pi * vib["blades"] * np.cumsum(prop) * dt
    tone = np.stack([np.sin(phase + k) for k in (0.0, 2.1, 4.2)], axis=1)
    f_m = (
        f * (1.0 + err.sf_f) + err.bias_f + err.sigma_white_f * rng.standard_normal((n, 3))
        + scale[:, None] * (vib["accel_broadband_m_s2"] * rng.standard_normal((n, 3))
                            + vib["accel_tone_m_s2"] * tone)
    )  # fmt: skip
    w_m = (
        w * (1.0 + err.sf_w) + err.bias_w + err.sigma_white_w * rng.standard_normal((n, 3))
        + scale[:, None] * vib["gyro_broadband_rad_s"] * rng.standard_normal((n, 3))
    )  # fmt: skip
    return f_m, w_m, err


def ned_offset_to_lla(lla: np.ndarray, d_ned: np.ndarray) -> np.ndarray:
    """Add small NED offsets (N, 3) [m] to positions ``lla`` (N, 3) (VDMNav eq. (19) with D^-1)."""
    lat, h = lla[:, 0], lla[:, 2]
    s2 = np.sin(lat) ** 2
    w = np.sqrt(1.0 - earth.E2 * s2)
    M, N = earth.A * (1.0 - earth.E2) / w**3, earth.A / w
    out = lla.copy()
    out[:, 0] += d_ned[:, 0] / (M + h)
    out[:, 1] += d_ned[:, 1] / ((N + h) * np.cos(lat))
    out[:, 2] -= d_ned[:, 2]
    return out


def antenna_truth(rows: np.ndarray, r_bG: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Antenna position (N, 3) [lat, lon, h] and velocity (N, 3) [m/s] of stored rows.

    Velocity: eq. (20), ``v_n + (R_nb Omega_ib^b - Omega_ie^n R_nb) r_bG``."""
    x = rows[:, L.ST_X : L.ST_X + L.NX]
    R = quat_to_dcm_many(x[:, L.X_Q : L.X_Q + 4])
    lever_n = R @ r_bG
    pos = ned_offset_to_lla(x[:, 0:3], lever_n)
    w = x[:, L.X_W : L.X_W + 3]
    w_ie = np.stack([earth.OMEGA_IE * np.cos(x[:, 0]), np.zeros(len(x)),
                     -earth.OMEGA_IE * np.sin(x[:, 0])], axis=1)  # fmt: skip
    vel = (x[:, L.X_V : L.X_V + 3] + np.einsum("nij,nj->ni", R, np.cross(w, r_bG))
           - np.cross(w_ie, lever_n))  # fmt: skip
    return pos, vel


def gnss_latency(n: int, mean_s: float, max_s: float | None,
                 rng: np.random.Generator) -> np.ndarray:  # fmt: skip
    """``n`` GNSS latencies [s] with mean ``mean_s`` and maximum ``max_s`` (default 2 mean):
    ``lo + (max - lo) B``, ``lo = mean / 2``, B ~ Beta(2, b) with b set for the mean (a skewed
    bump with a tail towards the maximum); constant when ``max == mean``."""
    hi = 2.0 * mean_s if max_s is None else float(max_s)
    lo = 0.5 * mean_s
    if mean_s <= 0.0 or hi - mean_s <= 1e-12 * max(hi, 1.0):
        return np.full(n, mean_s)
    b = 2.0 * (hi - mean_s) / (mean_s - lo)
    return np.asarray(lo + (hi - lo) * rng.beta(2.0, b, n))


def gnss_samples(rows: np.ndarray, dt: float, r_bG: np.ndarray, cfg: dict[str, Any],
                 rng: np.random.Generator) -> dict[str, np.ndarray]:  # fmt: skip
    """GNSS fixes at the given rows (period ``dt``): ``lla`` (N, 3), ``v_n`` (N, 3),
    ``latency`` (N,) [s] (arrival = sample time + latency), ``pos_err_ned`` (N, 3) [m]."""
    n = len(rows)
    pos, vel = antenna_truth(rows, r_bG)
    err = gauss_markov(n, np.asarray(cfg["gm_sigma_ned_m"]), float(cfg["gm_tau_s"]), dt, rng)
    err += rng.standard_normal((n, 3)) * np.asarray(cfg["white_sigma_ned_m"])
    lat_lon_h = ned_offset_to_lla(pos, err)
    v = vel + rng.standard_normal((n, 3)) * np.asarray(cfg["vel_sigma_ned_mps"])
    if "latency_mean_s" in cfg:
        lat = gnss_latency(n, float(cfg["latency_mean_s"]), cfg.get("latency_max_s"), rng)
    else:
        lat = float(cfg["latency_base_s"]) + rng.exponential(float(cfg["latency_exp_mean_s"]), n)
        spike = rng.uniform(0.0, 1.0, n) < float(cfg["latency_spike_prob"])
        lo, hi = cfg["latency_spike_s"]
        lat[spike] += rng.uniform(float(lo), float(hi), int(spike.sum()))
    return {"lla": lat_lon_h, "v_n": v, "latency": lat, "pos_err_ned": err}


def air_relative_body(rows: np.ndarray) -> np.ndarray:
    """Air-relative velocity in body axes (N, 3) [m/s] of stored rows."""
    x = rows[:, L.ST_X : L.ST_X + L.NX]
    R = quat_to_dcm_many(x[:, L.X_Q : L.X_Q + 4])
    dv = x[:, L.X_V : L.X_V + 3] - rows[:, L.ST_WIND : L.ST_WIND + 3]
    return np.einsum("nji,nj->ni", R, dv)


def baro_samples(rows: np.ndarray, dt: float, cfg: dict[str, Any],
                 rng: np.random.Generator) -> np.ndarray:  # fmt: skip
    """Barometric height [m]: ellipsoidal height + offset + Gauss-Markov drift + white."""
    n = len(rows)
    h = rows[:, L.ST_X + 2]
    drift = gauss_markov(n, np.array([cfg["drift_sigma_m"]]), float(cfg["drift_tau_s"]), dt, rng)
    off = float(cfg["offset_sigma_m"]) * rng.standard_normal()
    return np.asarray(h + off + drift[:, 0] + cfg["white_sigma_m"] * rng.standard_normal(n))


def airspeed_samples(rows: np.ndarray, r_bP: np.ndarray, cfg: dict[str, Any],
                     rng: np.random.Generator) -> np.ndarray:  # fmt: skip
    """Pitot true airspeed [m/s] along body x at the pitot position ``r_bP``."""
    V_b = air_relative_body(rows)
    w = rows[:, L.ST_X + L.X_W : L.ST_X + L.X_W + 3]
    vx = V_b[:, 0] + np.cross(w, r_bP)[:, 0]
    sf = 1.0 + float(cfg["scale_sigma"]) * rng.standard_normal()
    return np.asarray(vx * sf + cfg["white_sigma_mps"] * rng.standard_normal(len(rows)))


def rpm_samples(rows: np.ndarray, cfg: dict[str, Any], rng: np.random.Generator) -> np.ndarray:
    """Propeller speed [rev/min] with white noise."""
    n_rev = rows[:, L.ST_X + L.X_A]
    return np.asarray(60.0 * n_rev + cfg["white_sigma_rpm"] * rng.standard_normal(len(rows)))
