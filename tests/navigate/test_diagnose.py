"""navigate's integrity diagnostics (`navigate.diagnose`): what it prints, when it fails."""

from __future__ import annotations

from typing import Any

import pytest

from vdm_estimator.navigate import diagnose


def _meta(unhealthy: float) -> dict[str, Any]:
    health = {"resets": [1.0], "guard_resets": 0, "unhealthy_fraction": unhealthy,
              "epochs": 1000, "flags": {"pitot_scale": 0.4, "runaway": 0.0}}  # fmt: skip
    stats = {
        "imu": {"accepted": 990, "rejected": 10, "received": 1000, "withheld": 0},
        "airspeed": {"accepted": 60, "rejected": 0, "received": 100, "withheld": 40},
    }
    return {"health": {"vdm": health}, "stats": {"vdm": stats}}


def test_a_healthy_run_prints_its_counts_and_passes(capsys: pytest.CaptureFixture[str]) -> None:
    meta = _meta(0.1)
    assert diagnose(meta, ["vdm"], {"vdm"}) == []
    err = capsys.readouterr().err
    assert "health resets 1" in err and "pitot_scale 40 %" in err and "runaway" not in err
    assert "imu 10/1000" in err and "airspeed withheld 40/100 (not validated)" in err
    assert meta["problems"] == []


def test_an_unhealthy_or_missing_run_fails(capsys: pytest.CaptureFixture[str]) -> None:
    problems = diagnose(_meta(0.7), ["vdm", "vdm_airspeed"], {"vdm"})
    assert problems == ["method 'vdm_airspeed' produced no solution",
                        "vdm unhealthy 70 % of the flight"]  # fmt: skip
    assert "navigate: error: vdm unhealthy 70 %" in capsys.readouterr().err
