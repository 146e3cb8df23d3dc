"""``vdmnav outage-check`` end to end on a short protocol (real simulation, identification and
navigation; tp2 only).

The study itself (10-minute calibration, 5- and 8-minute outages on two flights) is the command
with its default protocol, run by hand and reported in ``docs/results.md`` round 9: its verdicts
(identified no worse than the priors, better than coasting) are the command's output, not
assertions of the suite. It replaced a module fixture of six flights and nine navigation runs
(200-320 s of the suite's time, until round 8). This test runs the ``quick`` protocol: the same
steps on a 140-s calibration flight (identification over its first 80 s, one 40-s outage) and a
90-s second flight (one 25-s outage): its numbers say nothing about accuracy, only that every
step runs, is wired to the right inputs, and that a re-run reuses the work folder.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from shared import keys
from shared.flightlog import read_flight
from vdm_estimator.cli import main
from vdm_estimator.config import CONFIG_DIR, load_platform_config
from vdm_estimator.identify.outage_check import COLUMNS, PLATFORMS, QUICK, simulate_flight
from vdm_estimator.sim.link_rates import LinkRates, stream_rate_hz

Checked = tuple[Path, dict[str, Any], list[str]]


@pytest.fixture(scope="module")
def checked(tmp_path_factory: pytest.TempPathFactory) -> Checked:
    work = tmp_path_factory.mktemp("outage_check")
    out = work / "check.json"
    argv = ["outage-check", "--platform", "tp2", "--protocol", "quick", "--work", str(work)]
    assert main([*argv, "--json", str(out)]) == 0
    return work, json.loads(out.read_text()), argv


def test_tables_have_every_flight_outage_and_column(checked: Checked) -> None:
    _, res, _ = checked
    assert [f["flight"] for f in res["flights"]] == [p.name for p in QUICK.flights]
    assert [f["seed"] for f in res["flights"]] == [0, 100]
    for fl, plan in zip(res["flights"], QUICK.flights, strict=True):
        assert [(o["start_s"], o["duration_s"]) for o in fl["outages"]] == list(plan.outages)
        for o in fl["outages"]:
            assert set(o["cells"]) == {c[0] for c in COLUMNS}
            for cell in o["cells"].values():
                assert math.isfinite(cell["rms_h_m"]) and math.isfinite(cell["max_h_m"])
                assert 0.0 < cell["rms_h_m"] <= cell["max_h_m"]
            ident = o["cells"]["VDM identified"]["rms_h_m"]
            assert o["identified_no_worse_than_prior"] == (
                ident <= o["cells"]["VDM prior"]["rms_h_m"]
            )
            assert o["identified_better_than_coasting"] == (
                ident < o["cells"]["coasting"]["rms_h_m"]
            )


def test_identified_config_is_written_used_and_differs_from_the_prior(checked: Checked) -> None:
    work, res, _ = checked
    idn = res["identification"]
    assert idn["nav_source"] == "giinav"  # the navigation solution, not the simulator's truth
    assert idn["window_s"][1] == QUICK.calibration[1]
    assert 1 <= idn["identified"] <= idn["coefficients"]
    cfg = load_platform_config(idn["config"])  # the written config loads
    prior = load_platform_config("tp2")
    ident_vals = {c.name: c.value for c in cfg.coefficients}
    prior_vals = {c.name: c.value for c in prior.coefficients}
    assert set(ident_vals) == set(prior_vals)
    section = yaml.safe_load((work / "identified_coefficients.yaml").read_text())["coefficients"]
    moved = [k for k, v in section.items() if v["value"] != prior_vals[k]]
    assert sorted(moved) == sorted(idn["identified_names"])  # the others: written at the prior
    assert all(ident_vals[k] == section[k]["value"] for k in section)
    # each VDM run navigated with the config it is labelled with, and that made a difference
    for plan in QUICK.flights:
        ident_run = json.loads((work / "results" / f"{plan.name}_identified.json").read_text())
        prior_run = json.loads((work / "results" / f"{plan.name}_prior.json").read_text())
        assert Path(ident_run["config"]) == work / "identified.yaml"
        assert Path(prior_run["config"]) == CONFIG_DIR / "tp2.yaml"
        a = ident_run["outages"][0]["methods"]["vdm"]["rms_h_m"]
        b = prior_run["outages"][0]["methods"]["vdm"]["rms_h_m"]
        assert a != b


def test_coasting_error_grows_with_the_outage(checked: Checked) -> None:
    # the same IMU coasting for 40 s (calibration flight) and 25 s (second flight): the longer
    # outage ends further off; the end error grows faster than the outage (the position error of
    # an attitude / bias error grows with the square of time)
    _, res, _ = checked
    long_o, short_o = (fl["outages"][0] for fl in res["flights"])
    assert long_o["duration_s"] > short_o["duration_s"]
    assert long_o["cells"]["coasting"]["max_h_m"] > short_o["cells"]["coasting"]["max_h_m"]


def test_rerun_reuses_the_work_folder_and_prints_the_verdicts(
    checked: Checked, capsys: pytest.CaptureFixture[str]
) -> None:
    work, res, argv = checked
    t = time.perf_counter()
    assert main(argv) == 0
    assert time.perf_counter() - t < 10.0  # nothing simulated nor navigated again
    text = capsys.readouterr().out
    assert json.loads((work / "outage_check.json").read_text()) == res
    assert text.count("| outage | VDM identified | VDM prior | coasting | dead reckoning |") == 2
    assert text.count("identified no worse than prior") == 2
    assert text.count("identified better than coasting") == 2
    assert "85+40 s" in text and "50+25 s" in text
    # the quick protocol's 80-s calibration window is too short for identify's validation
    assert res["identification"]["validation"]["adopted"] is None
    assert "validation: not run (the window is" in text


def test_a_work_folder_of_another_check_is_refused(
    checked: Checked, capsys: pytest.CaptureFixture[str]
) -> None:
    work, _, argv = checked
    others = (["--protocol", "study"], ["--seed", "1"], ["--platform", "delta"],
              ["--rates", "10,5,3"])  # fmt: skip
    for other in others:
        assert main([*argv, *other]) == 2  # argparse: the last --protocol / --platform wins
        assert "another platform, seed, protocol or rates" in capsys.readouterr().err
    assert sorted(p.name for p in work.glob("*.mcap")) == ["calibration.mcap", "second.mcap"]


def test_telemetry_rate_flights_are_thinned(tmp_path: Path) -> None:
    # Given the quick protocol's second flight simulated for the telemetry-rate case (--rates)
    path = simulate_flight(PLATFORMS["tp2"], QUICK.flights[1], 0, tmp_path / "second.mcap",
                           LinkRates(10.0, 5.0, 3.0))  # fmt: skip
    # Then the check's flight is thinned to 10-Hz IMU and 3-Hz commands, the full-rate one kept
    log, full = read_flight(path), read_flight(tmp_path / "second.full.mcap")
    assert stream_rate_hz(full, keys.IMU) == pytest.approx(100.0, rel=0.01)
    assert stream_rate_hz(log, keys.IMU) == pytest.approx(10.0, rel=0.01)
    assert stream_rate_hz(log, keys.CC_RAW) == pytest.approx(3.0, rel=0.05)
    assert log.info.extra["link_rates_hz"] == "10-5-3hz"
    assert not list(tmp_path.glob("*.part.mcap"))
