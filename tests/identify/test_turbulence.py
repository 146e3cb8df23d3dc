"""``vdmnav identify`` in light turbulence (Dryden, the simulator's standard level).

Gusts move the true angle of attack, sideslip and airspeed faster than a segment wind can
follow; the default accelerometer air data (:mod:`vdm_estimator.identify.airdata`) resolve them
for the moment equations.  On two simulated 90 s ``short`` missions (seeds 0 and 1): the pitch
and yaw control and damping derivatives are determined and within 4 sigma of the simulator's
truth mapping; no truth-mapped coefficient is reported as determined and further than 4 sigma
from it (the force slopes, which turbulence attenuates, and the roll equation, which it leaves
poorly explained, are flagged); the gust-resolving air data explain the pitch equation far
better than the segment wind."""

from __future__ import annotations

import dataclasses
from functools import cache
from pathlib import Path

import pytest

sim_runner = pytest.importorskip("vdm_estimator.sim.runner")
from vdm_estimator.identify.api import Identification, identify, load_identification_config  # noqa: E402
from vdm_estimator.identify.flight import load_flight  # noqa: E402
from vdm_estimator.identify.preprocess import FlightInputs  # noqa: E402
from vdm_estimator.sim import scenarios  # noqa: E402
from vdm_estimator.sim.output import write_flight  # noqa: E402
from vdm_estimator.sim.wind import WindConfig  # noqa: E402

PITCH_YAW = ("C_My_de", "C_My_wy", "C_Mz_dr", "C_Mz_wz")


@cache
def _flight(seed: int, tmp: Path) -> FlightInputs:
    sc = dataclasses.replace(
        scenarios.SCENARIOS["short"], name=f"identify_light{seed}",
        wind=WindConfig(mean_n=(4.0, -2.0, 0.0), variation=0.0, turbulence="light"),
    )  # fmt: skip
    scenarios.SCENARIOS[sc.name] = sc
    try:
        run = sim_runner.simulate(sc.name, sim_runner.SimSettings(seed=seed))
    finally:
        del scenarios.SCENARIOS[sc.name]
    path = tmp / f"light{seed}.mcap"
    write_flight(run, path)
    return load_flight(path, "reference")


@cache
def _identify(seed: int, tmp: Path, air: str) -> Identification:
    return identify(_flight(seed, tmp), load_identification_config("tp2"), air=air)


@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("turbulence")


@pytest.mark.parametrize("seed", [0, 1])
def test_determined_coefficients_match_truth(seed: int, tmp: Path) -> None:
    fi = _flight(seed, tmp)
    res = _identify(seed, tmp, "accelerometer")
    reps = {r.name: r for r in res.coefficients}
    for name in PITCH_YAW:
        assert reps[name].determined, (name, reps[name].reason)
    for r in res.coefficients:
        if r.determined and r.name in fi.truth:
            z = (r.value - fi.truth[r.name]) / r.sigma
            assert abs(z) < 4.0, (r.name, r.value, r.sigma, fi.truth[r.name])
    # Turbulence attenuates the lift slope: flagged (and kept at its prior in the YAML).
    assert not reps["C_Fz_alpha"].determined and "turbulence" in reps["C_Fz_alpha"].reason
    assert "alpha" in res.fit.turbulent_angles and "turbulence" in res.report


def test_gust_resolving_air_data_explain_pitch(tmp: Path) -> None:
    res = _identify(0, tmp, "accelerometer").fit
    assert res.segment_explained is not None
    fine, seg = res.groups["My"].explained, res.segment_explained["My"]
    assert fine > 0.6 and fine > seg + 0.3, (fine, seg)
    assert "My accelerometer" in res.air_data
