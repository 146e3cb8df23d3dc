"""`vdmnav report`'s markdown: tables per group and the target verdicts."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pytest

from vdm_estimator import report_cmd
from vdm_estimator.report_cmd import (
    PAPER_CASES,
    SENSITIVITY_CASES,
    THIRD_PARTY_CASES,
    results_markdown,
    robust_target_lines,
)


def _m(rms: float) -> dict[str, Any]:
    return {
        "rms_h_m": rms,
        "max_h_m": 2 * rms,
        "end_h_m": 2 * rms,
        "rms_v_m": 1.0,
        "reconverge_s": 3.0,
    }


def _result(duration_s: float, **rms: float) -> dict[str, Any]:
    return {
        "flight": "f.mcap",
        "outages": [
            {
                "start_s": 360.0,
                "duration_s": duration_s,
                "methods": {k: _m(v) for k, v in rms.items()},
            }
        ],
    }


def test_targets_met_and_missed_are_reported() -> None:
    good = _result(
        480.0,
        vdm=40.0,
        vdm_full=38.0,
        vdm_airspeed=30.0,
        ins=500.0,
        dead_reckoning=60.0,
        wind_floor=20.0,
    )
    bad = _result(
        300.0,
        vdm=100.0,
        vdm_full=50.0,
        vdm_airspeed=90.0,
        ins=200.0,
        dead_reckoning=80.0,
        wind_floor=20.0,
    )
    text = results_markdown(
        [(PAPER_CASES[1], good), (PAPER_CASES[0], bad), (SENSITIVITY_CASES[0], good)],
        "vdmnav report",
    )
    assert "rtf15 6+8 min: VDM 40 m vs dead reckoning 60 m: met" in text
    assert "rtf15 6+8 min: coasting / VDM = 12.5 (target >= 5): met" in text
    assert "rtf14 6+5 min: VDM 100 m vs dead reckoning 80 m: missed by 1.25x" in text
    assert "rtf14 6+5 min: coasting / VDM = 2.0 (target >= 3): missed" in text
    assert "reduced 100 m vs full 50 m (+100%, target within 10 %): missed" in text
    # mean VDM (40 + 100) / 2 = 70 against a mean floor of 20: 3.5 > 2.5
    assert "= 3.5 (target <= 2.5): missed" in text
    assert "## sensitivity (base: rtf15)" in text
    assert "| coef error 30% | 6+8 min | 40 / 80 |" in text


def test_seed_spread_table_means_ranges_and_counts() -> None:
    from vdm_estimator.report_cmd import seed_spread_markdown

    s0 = [(PAPER_CASES[1], _result(480.0, vdm=100.0, ins=900.0, dead_reckoning=150.0))]
    s1 = [(PAPER_CASES[1], _result(480.0, vdm=300.0, ins=200.0, dead_reckoning=250.0))]
    s2 = [(PAPER_CASES[1], _result(480.0, vdm=200.0, ins=700.0, dead_reckoning=100.0)),
          (SENSITIVITY_CASES[0], _result(480.0, vdm=1.0, ins=1.0, dead_reckoning=1.0))]  # fmt: skip
    text = "\n".join(seed_spread_markdown({0: s0, 1: s1, 2: s2}))
    assert "## Seed spread (seeds 0, 1, 2)" in text
    row = "| paper-like flights | rtf15 | 6+8 min | 200 (100-300) | - | 600 (200-900) |"
    assert row + " 167 (100-250) | - | - |" in text
    # a case run on one seed only has its own row, its range of one value
    assert "| sensitivity (base: rtf15) | coef error 30% | 6+8 min | 1 (1-1) |" in text
    assert "better than inertial coasting in 2 of 4 outages" in text
    assert "no worse than wind-relative dead reckoning in 2 of 4" in text


def _nees(res: dict[str, Any], method: str, value: float) -> dict[str, Any]:
    res["outages"][0]["methods"][method]["nees_pos_h"] = value
    return res


def test_robust_targets_are_judged_on_means_over_seeds() -> None:
    rtf15, rtf14 = PAPER_CASES[1], PAPER_CASES[0]
    calm = next(c for c in SENSITIVITY_CASES if c.label == "wind 0")
    by_seed = {
        0: [
            (rtf15, _nees(_result(480.0, vdm=100.0, vdm_full=95.0, ins=900.0,
                                  dead_reckoning=150.0, vdm_airspeed=90.0), "vdm", 2.0)),
            (rtf14, _result(120.0, vdm=90.0, ins=80.0, dead_reckoning=50.0)),
            (calm, _result(480.0, vdm=50.0, ins=100.0)),
        ],
        1: [
            (rtf15, _nees(_result(480.0, vdm=300.0, vdm_full=200.0, ins=500.0,
                                  dead_reckoning=250.0, vdm_airspeed=260.0), "vdm", 5.0)),
            (rtf14, _result(120.0, vdm=70.0, ins=80.0, dead_reckoning=100.0)),
        ],
    }  # fmt: skip
    text = "\n".join(robust_target_lines(by_seed))
    # rtf15: mean VDM 200 against mean coasting 700 over two seeds: 0.29 <= 0.5
    assert "- rtf15 6+8 min: VDM / coasting = 0.29 over 2 seed(s) (target <= 0.5): met" in text
    # rtf14's 2-minute outage: mean 80 against 80: no worse, the 1.0 target of short outages
    assert "- rtf14 6+2 min: VDM / coasting = 1.00 over 2 seed(s) (target <= 1): met" in text
    assert "- calm air wind 0 6+8 min: VDM / coasting = 0.50 (target < 0.3): missed" in text
    # dead reckoning: rtf15 s0 (100 <= 150), rtf14 s1 (70 <= 100); calm air is not paper-like
    assert "no worse than wind-relative dead reckoning on 2 of 4 (target >= 4): missed" in text
    assert "VDM + airspeed better than dead reckoning on 1 of 2, diverged on 0" in text
    # reduced vs full on the seed means: 200 against 147.5 (+36 %)
    assert "reduced state within 10 % of the full state on 0 of 1 outages: missed" in text
    assert "rtf15 6+8 min +36%" in text
    assert "NEES per dof within 0.3-3 on 1 of 2 outage runs: missed" in text


def test_third_party_cases_simulate_with_jsbsim(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The report's JSBSim case runs ``simulate --engine jsbsim`` on the wheel's aircraft with the
    case's model and navigates with its platform config (the commands are recorded, not run:
    a real JSBSim flight of the report is 900 s)."""
    pytest.importorskip("jsbsim", reason="the jsbsim extra is not installed")
    calls: list[list[str]] = []

    def cli(argv: list[str]) -> int:
        calls.append(argv)
        if argv[0] == "evaluate":
            res = Path(argv[argv.index("--json") + 1])
            res.parent.mkdir(parents=True, exist_ok=True)
            res.write_text(json.dumps({"outages": []}))
        return 0

    monkeypatch.setattr(report_cmd, "_cli", cli)
    case = THIRD_PARTY_CASES[0]
    report_cmd.run_case(case, tmp_path, 1, None, quiet=True)
    sim, nav, _ = calls
    aircraft = report_cmd.jsbsim_aircraft_dir()
    assert aircraft is not None and (Path(aircraft) / "c172p" / "c172p.xml").exists()
    assert sim[sim.index("--engine") + 1] == "jsbsim"
    assert sim[sim.index("--aircraft-dir") + 1] == aircraft
    assert sim[sim.index("--model") + 1] == "c172p"
    assert sim[sim.index("--seed") + 1] == "1"
    assert nav[nav.index("--config") + 1] == "jsbsim_c172p"


def test_third_party_cases_left_out_with_a_reason_without_jsbsim(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    args = argparse.Namespace(no_sensitivity=True, no_third_party=False, only=None)
    monkeypatch.setattr(report_cmd, "jsbsim_aircraft_dir", lambda: None)
    cases, notes = report_cmd.select_cases(args)
    assert cases == list(PAPER_CASES)
    assert len(notes) == 1 and "jsbsim" in notes[0] and "not installed" in notes[0]


def test_assemble_reports_what_was_evaluated_and_lists_the_rest(tmp_path: Path) -> None:
    """``--assemble`` runs nothing: the report is made of the evaluations in the work folder
    (here rtf15 on seed 0 only) and names every case x seed without one."""
    res = tmp_path / "results"
    res.mkdir()
    (res / "rtf15.json").write_text(json.dumps(_result(480.0, vdm=100.0, ins=900.0)))
    out = tmp_path / "results.md"
    args = argparse.Namespace(
        no_sensitivity=True, no_third_party=True, only=None, work=str(tmp_path), seed=0,
        seeds="1", assemble=True, duration=None, reuse=False, quiet=True, out=str(out),
    )  # fmt: skip
    assert report_cmd.run(args) == 0
    text = out.read_text()
    assert "Produced by `vdmnav report --seeds 1 --assemble`" in text
    assert "- rtf15 6+8 min: VDM / coasting = 0.11 over 1 seed(s) (target <= 0.5): met" in text
    assert "- seed 0: not evaluated (`--assemble`): rtf14, off13, delta" in text
    assert "- seed 1: not evaluated (`--assemble`): rtf14, rtf15, off13, delta" in text
    assert not (tmp_path / "flights").exists()  # nothing was simulated
