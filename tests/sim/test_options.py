"""Sensitivity options: wind speed/direction, turbulence, GNSS latency, coefficient error, CLI."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from shared.messages import GnssPos
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.cli import add_parser, run
from vdm_estimator.sim.output import flight_info, messages
from vdm_estimator.sim.runner import SimRun, SimSettings, simulate


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_parser(p.add_subparsers())
    return p.parse_args(["simulate", *argv])


def _wind(r: SimRun) -> np.ndarray:
    return r.store[:, L.ST_WIND : L.ST_WIND + 3]


def test_wind_speed_and_direction_set_the_truth_mean() -> None:
    r = simulate("calm", SimSettings(duration_s=20.0, wind_speed=8.0, wind_dir_deg=90.0))
    np.testing.assert_allclose(_wind(r), np.tile([0.0, -8.0, 0.0], (len(r.store), 1)), atol=1e-12)
    light = simulate("calm", SimSettings(wind_speed=6.0, wind_dir_deg=225.0, turbulence="light"))
    mean = _wind(light).mean(axis=0)  # from the south-west: towards north-east
    assert np.hypot(mean[0], mean[1]) == pytest.approx(6.0, abs=1.0)
    assert np.degrees(np.arctan2(-mean[1], -mean[0])) % 360 == pytest.approx(225.0, abs=10.0)
    extra = flight_info(light).extra
    assert float(extra["wind_speed_mps"]) == pytest.approx(6.0)
    assert float(extra["wind_dir_from_deg"]) == pytest.approx(225.0)
    assert json.loads(extra["sim_settings"])["turbulence"] == "light"


def test_wind_speed_keeps_the_scenario_direction_and_scales_its_variation() -> None:
    r = simulate("short", SimSettings(duration_s=5.0, wind_speed=10.0))
    w = r.scenario.wind
    np.testing.assert_allclose(w.mean_n, np.array([4.0, -2.0, 0.0]) * 10.0 / np.hypot(4, 2))
    assert w.variation == pytest.approx(1.5 * 10.0 / np.hypot(4, 2))
    zero = simulate("short", SimSettings(duration_s=5.0, wind_speed=0.0)).scenario.wind
    assert zero.mean_n[:2] == (0.0, 0.0) or np.allclose(zero.mean_n[:2], 0.0)
    assert zero.variation == 0.0


def test_turbulence_levels_scale_the_gust_and_none_is_smooth() -> None:
    st = {"duration_s": 30.0, "wind_speed": 0.0, "seed": 2}
    none = _wind(simulate("short", SimSettings(**st, turbulence="none")))  # type: ignore[arg-type]
    light = _wind(simulate("short", SimSettings(**st, turbulence="light")))  # type: ignore[arg-type]
    mod = _wind(simulate("short", SimSettings(**st, turbulence="moderate")))  # type: ignore[arg-type]
    np.testing.assert_allclose(none, 0.0, atol=1e-12)  # no mean, no variation, no gust
    np.testing.assert_allclose(mod, 2.0 * light, rtol=1e-9, atol=1e-9)  # same noise, 2x sigma
    assert 0.4 < light[:, 0].std() < 2.0 and 0.2 < light[:, 2].std() < 1.4
    smooth = _wind(simulate("short", SimSettings(duration_s=30.0, turbulence="none")))
    step = np.abs(np.diff(smooth, axis=0)).max()
    assert step < 2e-4  # the slow variation only: 1.5 m/s over 900 s
    assert np.abs(np.diff(light, axis=0)).max() > 20 * step


def _latencies(r: SimRun) -> np.ndarray:
    g = [(t, m) for s, t, m in messages(r) if s == keys.GNSS_POS]
    assert all(isinstance(m, GnssPos) for _, m in g)
    return np.array([(t - m.t_ns) * 1e-9 for t, m in g])


def test_gnss_latency_statistics() -> None:
    r = simulate("short", SimSettings(gnss_latency_s=(0.15, 0.3)))
    lat = _latencies(r)
    assert len(lat) == 451
    assert lat.mean() == pytest.approx(0.15, abs=0.01)
    assert lat.min() >= 0.075 - 1e-9 and lat.max() <= 0.3 + 1e-9 and lat.max() > 0.25
    rec = json.loads(flight_info(r).extra["gnss_latency"])
    assert rec["model"] == {"kind": "beta", "mean_s": 0.15, "max_s": 0.3}
    assert rec["mean_s"] == pytest.approx(lat.mean(), abs=1e-9)
    assert rec["max_s"] == pytest.approx(lat.max(), abs=1e-9)
    only_mean = _latencies(
        simulate("short", SimSettings(duration_s=30.0, gnss_latency_s=(0.1, None)))
    )
    assert only_mean.mean() == pytest.approx(0.1, abs=0.01) and only_mean.max() <= 0.2 + 1e-9
    const = _latencies(simulate("short", SimSettings(duration_s=10.0, gnss_latency_s=(0.2, 0.2))))
    np.testing.assert_allclose(const, 0.2, atol=1e-9)


def _ratios(f: float, scenario: str) -> tuple[dict[str, float], dict[str, float | None]]:
    ex = flight_info(simulate(scenario, SimSettings(duration_s=1.0, perturbation=f))).extra
    truth = json.loads(ex["vdm_truth_coefficients"])
    ap = json.loads(ex["apriori_coefficients"])
    assert float(ex["perturbation_fraction"]) == f
    return {k: truth[k] / ap[k] for k in truth if ap.get(k)}, json.loads(
        ex["vdm_coefficient_errors"]
    )


@pytest.mark.parametrize("scenario", ["calm", "calm_delta"])
def test_coefficient_error_shows_in_the_recorded_truth(scenario: str) -> None:
    r0, e0 = _ratios(0.0, scenario)
    # coefficients the VDM maps one-to-one: equal to the a-priori values without perturbation
    direct = [k for k, v in e0.items() if v is not None and abs(v) < 0.02]
    assert len(direct) >= 6 and {"C_FT1", "C_Fz_alpha", "C_Mx_da"} <= set(direct)
    r3, e3 = _ratios(0.3, scenario)
    r10, _ = _ratios(1.0, scenario)
    d3 = np.log([r3[k] / r0[k] for k in direct])
    d10 = np.log([r10[k] / r0[k] for k in direct])
    assert 0.15 < np.sqrt(np.mean(np.expm1(d3) ** 2)) < 0.6  # ~30 % relative
    assert all(r10[k] > 0.0 for k in direct)  # 100 %: signs kept
    assert np.all(np.abs(d10) <= np.log(3.0) + 0.05)  # factor (1 + |z|)^(+/-1), |z| <= 2
    assert np.all(np.sign(d10[np.abs(d3) > 1e-3]) == np.sign(d3[np.abs(d3) > 1e-3]))
    assert np.mean(np.abs(d10)) > 2.0 * np.mean(np.abs(d3))
    for k in direct:
        assert abs(e3[k] or 0.0) == pytest.approx(abs(r3[k] - 1.0), abs=1e-9)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--wind-speed", "-1"], ["--wind-speed", "-1"]),
        (["--wind-speed", "fast"], ["--wind-speed", "fast"]),
        (["--wind-dir", "nan"], ["--wind-dir", "nan"]),
        (["--turbulence", "severe"], ["--turbulence", "severe"]),
        (["--gnss-latency-ms", "300:100"], ["--gnss-latency-ms", "300:100"]),
        (["--gnss-latency-ms", "a:b"], ["--gnss-latency-ms", "a:b"]),
        (["--gnss-latency-ms", "5000"], ["--gnss-latency-ms", "5000"]),
        (["--coef-error", "1.5"], ["--coef-error", "1.5"]),
    ],
)
def test_bad_flags_name_flag_and_value(
    argv: list[str], words: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        _parse(["--scenario", "calm", *argv])
    err = capsys.readouterr().err
    assert all(w in err for w in words), err


def test_bad_settings_name_the_field() -> None:
    with pytest.raises(ValueError, match="SimSettings.wind_speed"):
        SimSettings(wind_speed=-2.0)
    with pytest.raises(ValueError, match="SimSettings.turbulence.*'gusty'"):
        SimSettings(turbulence="gusty")
    with pytest.raises(ValueError, match="SimSettings.gnss_latency_s"):
        SimSettings(gnss_latency_s=(0.2, 0.1))
    with pytest.raises(ValueError, match="SimSettings.perturbation"):
        SimSettings(perturbation=-0.1)


def test_cli_records_the_options(tmp_path: Path) -> None:
    out = tmp_path / "f.mcap"
    args = _parse(["--scenario", "calm", "--duration", "3", "--wind-speed", "5",
                   "--wind-dir", "270", "--turbulence", "moderate", "--gnss-latency-ms",
                   "120:300", "--coef-error", "1.0", "--imu", "mems", "-o", str(out)])  # fmt: skip
    assert run(args) == 0
    extra = read_flight(out).info.extra
    st = json.loads(extra["sim_settings"])
    assert st["wind_speed"] == 5.0 and st["wind_dir_deg"] == 270.0
    assert st["turbulence"] == "moderate" and st["gnss_latency_s"] == [0.12, 0.3]
    assert st["perturbation"] == 1.0 and st["imu"] == "mems"
    assert json.loads(extra["wind"])["turbulence"] == "moderate"
    assert json.loads(extra["wind"])["mean_n"][1] == pytest.approx(5.0)  # from the west
    assert extra["imu_model"] == "mems"
