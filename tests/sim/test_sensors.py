"""Sensor error statistics against their configuration; GNSS latency; Dryden levels."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim import sensors as sn
from vdm_estimator.sim.config import load_imu, load_sensors
from vdm_estimator.sim.runner import SimRun
from vdm_estimator.sim.wind import LEVELS, WindConfig, wind_series


def _quiet(cfg: dict, **over: float) -> dict:
    c = copy.deepcopy(cfg)
    for grp in ("gyro", "accel"):
        for k in c[grp]:
            c[grp][k] = 0.0 if k != "bias_tau_s" else c[grp][k]
    for k in c["vibration"]:
        c["vibration"][k] = 0.0
    for k, v in over.items():
        grp, key = k.split("__")
        c[grp][key] = v
    return c


@pytest.mark.parametrize("model", ["stim318", "mems"])
def test_imu_white_noise_matches_random_walk_density(model: str, short_run: SimRun) -> None:
    cfg = load_imu(model)
    c = _quiet(cfg, gyro__arw_deg_per_sqrt_h=cfg["gyro"]["arw_deg_per_sqrt_h"],
               accel__vrw_m_per_s_per_sqrt_h=cfg["accel"]["vrw_m_per_s_per_sqrt_h"])  # fmt: skip
    rng = np.random.default_rng(0)
    f, w, _ = sn.imu_samples(short_run.store, short_run.dt_store, c, short_run.trim.n, rng)
    f0, w0 = sn.imu_truth(short_run.store, short_run.dt_store)
    dt = short_run.dt_store
    s_w = cfg["gyro"]["arw_deg_per_sqrt_h"] * math.pi / 180.0 / 60.0 / math.sqrt(dt)
    s_f = cfg["accel"]["vrw_m_per_s_per_sqrt_h"] / 60.0 / math.sqrt(dt)
    np.testing.assert_allclose(np.std(w - w0, axis=0), s_w, rtol=0.05)
    np.testing.assert_allclose(np.std(f - f0, axis=0), s_f, rtol=0.05)


def test_imu_bias_instability_and_turn_on() -> None:
    cfg = load_imu("mems")
    c = _quiet(cfg, gyro__bias_instability_deg_per_h=31.0, gyro__bias_tau_s=2.0,
               accel__turn_on_sigma_mg=8.0)  # fmt: skip
    errs = [sn.imu_errors(20000, 0.01, c, np.random.default_rng(s)) for s in range(40)]
    bw = np.concatenate([e.bias_w for e in errs])
    assert np.std(bw) == pytest.approx(31.0 * math.pi / 180 / 3600, rel=0.08)
    # Gauss-Markov correlation over one time constant: exp(-1)
    x = errs[0].bias_w[:, 0]
    rho = np.corrcoef(x[:-200], x[200:])[0, 1]
    assert rho == pytest.approx(math.exp(-1.0), abs=0.1)
    turn_on = np.array([e.bias_f[0] for e in errs]).ravel()
    assert np.std(turn_on) == pytest.approx(8.0 * 9.80665e-3, rel=0.25)
    assert all(np.ptp(e.bias_f, axis=0).max() < 1e-12 for e in errs)  # constant in time


def test_gnss_error_statistics_and_latency(short_run: SimRun) -> None:
    cfg = copy.deepcopy(load_sensors()["gnss"])
    cfg["gm_tau_s"] = 1.0
    rows = np.repeat(short_run.store[:1], 20000, axis=0)
    g = sn.gnss_samples(rows, 0.2, short_run.model.r_bG, cfg, np.random.default_rng(5))
    expect = np.hypot(cfg["gm_sigma_ned_m"], cfg["white_sigma_ned_m"])
    np.testing.assert_allclose(np.std(g["pos_err_ned"], axis=0), expect, rtol=0.05)
    pos, vel = sn.antenna_truth(rows[:1], short_run.model.r_bG)
    np.testing.assert_allclose(np.std(g["v_n"] - vel, axis=0), cfg["vel_sigma_ned_mps"], rtol=0.05)
    lat = g["latency"]
    assert lat.min() >= cfg["latency_base_s"]
    assert (
        lat.max()
        <= cfg["latency_base_s"] + 20 * cfg["latency_exp_mean_s"] + cfg["latency_spike_s"][1]
    )
    assert np.any(np.diff(np.arange(len(lat)) * 0.2 + lat) < 0.0)  # some arrive out of order


def test_gnss_antenna_lever_arm(short_run: SimRun) -> None:
    rows = short_run.store[::50]
    pos0, vel0 = sn.antenna_truth(rows, np.zeros(3))
    pos, vel = sn.antenna_truth(rows, short_run.model.r_bG)
    from shared import earth

    for k in range(0, len(rows), 10):
        d = earth.lla_to_ned(pos[k], pos0[k])
        R = sn.quat_to_dcm_many(rows[k : k + 1, L.ST_X + L.X_Q : L.ST_X + L.X_Q + 4])[0]
        np.testing.assert_allclose(d, R @ short_run.model.r_bG, atol=2e-3)
    assert np.max(np.abs(vel - vel0)) > 0.01


@pytest.mark.parametrize("level", ["light", "moderate"])
def test_dryden_turbulence_levels(level: str) -> None:
    cfg = WindConfig(mean_n=(3.0, 0.0, 0.0), variation=0.0, turbulence=level)
    w = wind_series(cfg, 50 * 4000, 0.02, 25.0, np.random.default_rng(2))
    su, sw, _, _ = LEVELS[level]
    np.testing.assert_allclose(np.std(w, axis=0), [su, su, sw], rtol=0.1)
    assert np.mean(w[:, 0]) == pytest.approx(3.0, abs=0.5)  # ~4 sigma of a 4000-s mean


def test_air_data_sensors_match_config(short_run: SimRun) -> None:
    cfg = load_sensors()
    rows = short_run.store
    ca = copy.deepcopy(cfg["airspeed"])
    ca["scale_sigma"] = 0.0
    V_b = sn.air_relative_body(rows)
    w = rows[:, L.ST_X + L.X_W : L.ST_X + L.X_W + 3]
    tas = V_b[:, 0] + np.cross(w, short_run.model.r_bP)[:, 0]
    va = sn.airspeed_samples(rows, short_run.model.r_bP, ca, np.random.default_rng(1))
    assert np.std(va - tas) == pytest.approx(ca["white_sigma_mps"], rel=0.05)
    assert np.mean(np.abs(tas - rows[:, L.ST_VA])) < 0.5  # pitot along x ~ airspeed
    cb = copy.deepcopy(cfg["baro"])
    hb = sn.baro_samples(rows, short_run.dt_store, cb, np.random.default_rng(2))
    err = hb - rows[:, L.ST_X + 2]
    assert np.std(np.diff(err)) / math.sqrt(2) == pytest.approx(cb["white_sigma_m"], rel=0.1)
    rpm = sn.rpm_samples(rows, cfg["rpm"], np.random.default_rng(3))
    e = rpm - 60.0 * rows[:, L.ST_X + L.X_A]
    assert np.std(e) == pytest.approx(cfg["rpm"]["white_sigma_rpm"], rel=0.05)


def test_vibration_grows_with_propeller_speed(short_run: SimRun) -> None:
    cfg = load_imu("stim318")
    c = _quiet(cfg, vibration__accel_broadband_m_s2=0.2)
    f, _, _ = sn.imu_samples(short_run.store, short_run.dt_store, c, 60.0, np.random.default_rng(0))
    f0, _ = sn.imu_truth(short_run.store, short_run.dt_store)
    n = short_run.store[1:, L.ST_X + L.X_A]
    e = np.linalg.norm(f - f0, axis=1)
    hi, lo = n > np.quantile(n, 0.8), n < np.quantile(n, 0.2)
    ratio = np.mean(e[hi]) / np.mean(e[lo])
    expect = np.mean((n[hi] / 60.0) ** 2) / np.mean((n[lo] / 60.0) ** 2)
    assert ratio == pytest.approx(expect, rel=0.15)
    assert ratio > 1.1
