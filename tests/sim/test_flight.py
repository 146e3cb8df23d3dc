"""The flight log of a simulated flight: streams, determinism, clocks, outages, metadata, CLI."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TypeVar, cast

import numpy as np
import pytest

from shared import keys
from shared.flightlog import FlightLog, read_flight
from shared.messages import (
    ControlCommand,
    ControlCommandRaw,
    ImuSample,
    Message,
    Reference,
    TimeSync,
)
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.cli import add_parser, run
from vdm_estimator.sim.config import load_sensors, load_truth
from vdm_estimator.sim.output import messages, write_flight
from vdm_estimator.sim.runner import SimRun, SimSettings, simulate
from vdm_estimator.sim.scenarios import SCENARIOS, get_scenario
from vdm_estimator.sim.sensors import imu_truth
from vdm_estimator.sim.trim import VDM_NAMES_CONV, TrimError, trim, vdm_truth_coefficients

M = TypeVar("M", bound=Message)


def _msgs(fl: FlightLog, suffix: str, cls: type[M]) -> list[M]:
    out = fl.stream(suffix)
    assert all(isinstance(m, cls) for m in out)
    return cast(list[M], out)


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_parser(p.add_subparsers())
    return p.parse_args(["simulate", *argv])


def test_same_seed_same_flight_other_seed_other_flight(short_run: SimRun) -> None:
    again = simulate("short", SimSettings(seed=3))
    np.testing.assert_array_equal(again.store, short_run.store)
    a, b = messages(again)[:3000], messages(short_run)[:3000]
    assert a == b
    other = simulate("short", SimSettings(seed=4))
    assert not np.allclose(other.store[:, L.ST_X + 2], short_run.store[:, L.ST_X + 2])


def test_streams_rates_and_kinds(short_flight: Path) -> None:
    fl = read_flight(short_flight)
    assert fl.count(keys.IMU) == 9000  # 100 Hz for 90 s
    assert fl.count(keys.GNSS_POS) == fl.count(keys.GNSS_VEL) == 451
    assert fl.count(keys.CC) == fl.count(keys.CC_RAW) == pytest.approx(4500, abs=5)
    assert fl.count(keys.TIME_SYNC) == 90
    assert fl.count(keys.REFERENCE_TRUTH) == 1801
    for k in (keys.BARO, keys.AIRSPEED, keys.RPM):
        assert fl.count(k) == 1801
    ref = _msgs(fl, keys.REFERENCE_TRUTH, Reference)[0]
    assert len(ref.actuators) == 4
    imu = _msgs(fl, keys.IMU, ImuSample)
    assert imu[0].t_ns == fl.info.t0_ns + 10_000_000 and imu[0].dt_s == pytest.approx(0.01)


def test_gnss_arrives_late_and_out_of_order(short_flight: Path) -> None:
    fl = read_flight(short_flight)
    cfg = load_sensors()["gnss"]
    items = [(lt, m.t_ns) for s, lt, m in fl.messages([keys.GNSS_POS])]
    lat = np.array([lt - t for lt, t in items]) * 1e-9
    assert lat.min() >= cfg["latency_base_s"] - 1e-9
    t_in_arrival_order = [t for _, t in sorted(items)]
    assert any(b < a for a, b in zip(t_in_arrival_order, t_in_arrival_order[1:], strict=False))


def test_autopilot_clock_drift_offset_and_jitter(short_flight: Path) -> None:
    fl = read_flight(short_flight)
    cfg = load_sensors()["autopilot_clock"]
    raw = _msgs(fl, keys.CC_RAW, ControlCommandRaw)
    cc = _msgs(fl, keys.CC, ControlCommand)
    t_ap = np.array(sorted(m.t_ap_ns for m in raw), dtype=np.float64)
    t_gps = np.array(sorted(m.t_ns for m in cc), dtype=np.float64) - fl.info.t0_ns
    assert len(t_ap) == len(t_gps)
    slope, icpt = np.polyfit(t_gps * 1e-9, t_ap * 1e-9, 1)
    assert abs(slope - 1.0) <= cfg["drift_ppm_max"] * 1e-6
    assert 0.0 < icpt <= cfg["offset_s_max"]
    resid = t_ap * 1e-9 - (slope * t_gps * 1e-9 + icpt)
    assert np.std(resid) == pytest.approx(cfg["jitter_sigma_s"], rel=0.2)
    clock = json.loads(fl.info.extra["ap_clock"])
    assert slope - 1.0 == pytest.approx(clock["drift_ppm"] * 1e-6, abs=2e-6)
    ts = _msgs(fl, keys.TIME_SYNC, TimeSync)
    pred = slope * (np.array([m.t_ns for m in ts]) - fl.info.t0_ns) * 1e-9 + icpt
    assert np.max(np.abs(np.array([m.t_ap_ns for m in ts]) * 1e-9 - pred)) < 0.005
    assert all(m.t_ns == 0 for m in raw)


def test_outages_and_truth_coefficients_recorded(short_flight: Path) -> None:
    fl = read_flight(short_flight)
    assert fl.info.outages == ((45.0, 20.0),)
    assert fl.info.scenario == "short" and fl.info.platform == "tp2" and fl.info.seed == 3
    coefs = json.loads(fl.info.extra["vdm_truth_coefficients"])
    assert set(coefs) == set(VDM_NAMES_CONV)
    assert coefs["C_Fz_alpha"] < 0 and coefs["C_My_de"] < 0 and coefs["C_Mx_da"] > 0


def test_standard_scenarios_match_the_paper() -> None:
    assert get_scenario("rtf14").duration_s == 28 * 60
    assert get_scenario("rtf14").outages == ((540.0, 300.0), (1080.0, 300.0))
    assert get_scenario("rtf15").duration_s == 16 * 60
    assert get_scenario("rtf15").outages == ((360.0, 480.0),)
    assert get_scenario("off13").duration_s == 23 * 60
    assert [d for _, d in get_scenario("off13").outages] == [120.0]
    assert get_scenario("delta").platform == "concordes"
    assert [d for _, d in get_scenario("delta").outages] == [120.0]
    with pytest.raises(KeyError, match="known: rtf14"):
        get_scenario("nope")


def test_vdm_mapping_without_perturbation_matches_the_truth_derivatives() -> None:
    m = load_truth("tp2")
    tr = trim(m, m.airspeed, np.array([0.81, 0.11, 600.0]), 0.0, np.zeros(3))
    c = vdm_truth_coefficients(m, tr)
    assert c["C_FT1"] == pytest.approx(m.param("CT0"), rel=1e-6)
    assert c["C_FT3"] == pytest.approx(m.param("CT2"), rel=1e-6)
    assert c["C_My_de"] == pytest.approx(m.param("Cmde"), rel=1e-6)
    assert c["C_Mx_da"] == pytest.approx(m.param("Clda"), rel=0.02)
    assert c["C_Fz_alpha"] == pytest.approx(-m.param("CLa"), rel=0.05)
    assert c["C_My_wy"] == pytest.approx(m.param("Cmq"), rel=0.02)


def test_trim_impossible_raises() -> None:
    m = load_truth("concordes")
    with pytest.raises(TrimError, match="no trim"):
        trim(m, 60.0, np.array([0.81, 0.11, 600.0]), 0.0, np.zeros(3))


def test_cli_list_and_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert run(_parse(["--list"])) == 0
    out = capsys.readouterr().out
    for name in SCENARIOS:
        assert name in out
    assert run(_parse(["--scenario", "nope", "-o", str(tmp_path / "x.mcap")])) == 1
    assert "unknown scenario 'nope'" in capsys.readouterr().err
    assert run(_parse(["--scenario", "short"])) == 2


def test_cli_writes_a_short_delta_flight(tmp_path: Path) -> None:
    out = tmp_path / "d.mcap"
    assert run(_parse(["--scenario", "short_delta", "--duration", "20", "--seed", "2",
                       "-o", str(out)])) == 0  # fmt: skip
    fl = read_flight(out)
    assert fl.info.platform == "concordes" and fl.info.duration_s == 20.0
    assert fl.info.outages == ()  # the outage at 45 s lies after the end
    assert len(_msgs(fl, keys.CC, ControlCommand)[0].u) == 3
    assert len(json.loads(fl.info.extra["vdm_truth_coefficients"])) == 14


def test_imu_rate_option_and_bad_rate() -> None:
    r = simulate("calm", SimSettings(duration_s=2.0, imu_rate_hz=200))
    assert r.dt_store == pytest.approx(0.005) and len(r.store) == 401
    fast = simulate("calm", SimSettings(duration_s=1.0, imu_rate_hz=1000))
    assert fast.dt == pytest.approx(0.001) and len(fast.store) == 1001
    assert r.dt == pytest.approx(1.0 / 600.0)
    with pytest.raises(ValueError, match="IMU rate 300 Hz"):
        simulate("calm", SimSettings(duration_s=1.0, imu_rate_hz=300))
    with pytest.raises(ValueError, match="baro.rate_hz 20.0 must divide the IMU rate 250"):
        simulate("calm", SimSettings(duration_s=1.0, imu_rate_hz=250))


def test_actuator_truth_in_vdm_form(short_flight: Path) -> None:
    act = json.loads(read_flight(short_flight).info.extra["actuators_truth"])
    assert [a["name"] for a in act] == ["n", "da", "de", "dr"]
    assert 0.01 < act[0]["tau"] < 0.5 and act[0]["gain"] > 0.0
    m = load_truth("tp2")
    assert act[2]["offset"] == pytest.approx(m.param("off_2"))


def test_recorded_imu_errors_are_those_of_the_stream(tmp_path: Path) -> None:
    # Given a MEMS IMU (large biases), the recorded mean gyro bias is what the samples show
    run = simulate("calm", SimSettings(seed=5, duration_s=30.0, imu="mems"))
    path = tmp_path / "m.mcap"
    write_flight(run, path)
    fl = read_flight(path)
    errs = json.loads(fl.info.extra["imu_errors_truth"])
    w_true = imu_truth(run.store, run.dt_store)[1]
    w_meas = np.array([m.omega_b for m in _msgs(fl, keys.IMU, ImuSample)])
    scale = 1.0 + np.array(errs["sf_w"])
    resid = np.mean(w_meas - w_true * scale, axis=0)
    np.testing.assert_allclose(resid, errs["bias_w_mean"], atol=2e-4)
    assert np.max(np.abs(errs["bias_w_start"])) > 1e-3  # MEMS turn-on bias: 720 deg/h sigma
