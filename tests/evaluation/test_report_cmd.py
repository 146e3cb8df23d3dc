"""`vdmnav report`'s markdown: tables per group and the target verdicts."""

from __future__ import annotations

from typing import Any

from vdm_estimator.report_cmd import PAPER_CASES, SENSITIVITY_CASES, results_markdown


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
    assert "## Seed spread (paper-like flights, seeds 0, 1, 2)" in text
    assert "| rtf15 | 6+8 min | 200 (100-300) | - | 600 (200-900) | 167 (100-250) | - | - |" in text
    assert "coef error" not in text  # sensitivity cases are not in the spread
    assert "better than inertial coasting in 2 of 3 outages" in text
    assert "no worse than wind-relative dead reckoning in 1 of 3" in text
