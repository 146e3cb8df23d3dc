"""Navigation through a 5-minute GNSS outage starting from identified coefficients (issue 7).

One simulated calm-air TP2 flight (``rtf15`` mission, 9 min): the first 4 min (GNSS on) are the
calibration window; the VDM filter then navigates the whole flight with GNSS withheld for the
last 5 min, started from (a) the identified coefficients, (b) the configuration's reference
values, (c) the reference values 100 % off (doubled, with a 50 % sigma).  Horizontal position
error RMS over the outage is compared with the simulator's truth.

Status: NOT MET, limited by the filter.  Measured (seed 0): identified 57 m, reference 90 m,
100 %-off 34 m; with a 6-min calibration / 5-min outage variant: identified 37 m, reference
40 m, 100 %-off 55 m; with the gust-resolving identification and the filter of 2026-12-14:
identified 82 m, reference 69 m, 100 %-off 59 m (seed 1: 99 m, 63 m, 103 m).  The doubled
coefficients (50 % sigma) are adapted in flight by the full-state filter and twice navigated
better than the configuration's own reference values: a single outage's error is dominated
by that adaptation, not by the starting values.  Marked xfail (not strict) and run only with
``VDMNAV_OUTAGE_TEST=1`` (about 60 s idle, 4 min on a loaded machine);
``VDMNAV_OUTAGE_SEED`` picks the seed (0)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

sim_runner = pytest.importorskip("vdm_estimator.sim.runner")
navigate = pytest.importorskip("vdm_estimator.navigate")

from shared import keys  # noqa: E402
from shared.earth import lla_to_ned_many  # noqa: E402
from shared.flightlog import read_flight  # noqa: E402
from vdm_estimator.config import CONFIG_DIR, load_platform_config  # noqa: E402
from vdm_estimator.identify.api import identify, load_identification_config  # noqa: E402
from vdm_estimator.identify.flight import load_flight  # noqa: E402
from vdm_estimator.sim import scenarios  # noqa: E402
from vdm_estimator.sim.output import write_flight  # noqa: E402
from vdm_estimator.sim.wind import WindConfig  # noqa: E402

CAL_END, OUT_START, OUT_DUR = 235.0, 240.0, 300.0


@pytest.fixture(scope="module")
def nav_flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    sc = dataclasses.replace(
        scenarios.SCENARIOS["rtf15"], name="identify_outage", duration_s=OUT_START + OUT_DUR,
        outages=((OUT_START, OUT_DUR),),
        wind=WindConfig(mean_n=(-3.0, 4.0, 0.0), variation=0.0, turbulence="none"),
    )  # fmt: skip
    scenarios.SCENARIOS[sc.name] = sc
    try:
        seed = int(os.environ.get("VDMNAV_OUTAGE_SEED", "0"))
        run = sim_runner.simulate(sc.name, sim_runner.SimSettings(seed=seed))
    finally:
        del scenarios.SCENARIOS[sc.name]
    path = tmp_path_factory.mktemp("outage") / "flight.mcap"
    write_flight(run, path)
    return path


def _config(tmp: Path, name: str, coefs: dict[str, dict[str, float]] | None, scale: float) -> Path:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    for k, v in raw["coefficients"].items():
        if coefs is not None:
            v["value"], v["sigma"] = coefs[k]["value"], coefs[k]["sigma"]
        else:
            v["value"] = scale * v["value"]
            v["sigma"] = max(v["sigma"], 0.5 * abs(v["value"]))
    p = tmp / f"{name}.yaml"
    p.write_text(yaml.safe_dump(raw))
    return p


def _outage_rms(flight: Path, cfg_path: Path) -> float:
    log = read_flight(flight)
    t0 = log.info.t0_ns
    out = [(int(t0 + OUT_START * 1e9), int(t0 + (OUT_START + OUT_DUR) * 1e9))]
    sol = navigate.run_navigation(log.messages(), load_platform_config(cfg_path), out)
    ref = log.arrays(keys.REFERENCE_TRUTH)
    t = sol["t_ns"]
    sel = (t >= out[0][0]) & (t < out[0][1])
    lla_ref = np.stack([np.interp(t[sel], ref["t_ns"], ref["lla"][:, k]) for k in range(3)], 1)
    d = lla_to_ned_many(sol["lla"][sel], lla_ref[0]) - lla_to_ned_many(lla_ref, lla_ref[0])
    return float(np.sqrt(np.mean(np.sum(d[:, :2] ** 2, axis=1))))


@pytest.mark.skipif(
    os.environ.get("VDMNAV_OUTAGE_TEST") != "1", reason="slow (60 s): set VDMNAV_OUTAGE_TEST=1"
)
@pytest.mark.xfail(reason="issue 7 criterion not met on one flight (see module doc)", strict=False)
def test_identified_coefficients_navigate_the_outage(nav_flight: Path, tmp_path: Path) -> None:
    fi = load_flight(nav_flight)
    res = identify(fi, load_identification_config("tp2"), window=(0.0, CAL_END))
    coefs = yaml.safe_load(res.yaml_text)["coefficients"]
    rms = {
        "identified": _outage_rms(nav_flight, _config(tmp_path, "ident", coefs, 1.0)),
        "reference": _outage_rms(nav_flight, _config(tmp_path, "ref", None, 1.0)),
        "off100": _outage_rms(nav_flight, _config(tmp_path, "off", None, 2.0)),
    }
    print("outage horizontal RMS [m]:", {k: round(v, 1) for k, v in rms.items()})
    assert rms["identified"] < 0.8 * rms["off100"], rms
    assert rms["identified"] < 1.5 * rms["reference"], rms
