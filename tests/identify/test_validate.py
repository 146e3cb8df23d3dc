"""Predictive validation of identified coefficients (``identify/validate.py``; issue 14 sec. 3:
identification never makes navigation worse than the priors).

The decision and the written section are checked on their own; the navigation itself on the
90-s ``short`` mission (steady wind, no turbulence) with a compressed layout (one 25-s outage
after a 45-s lead): a section whose thrust and drag constants are far off is refused and written
at the priors, with both scores in the report."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml
from conftest import config

from vdm_estimator.config import CONFIG_DIR, generic_coefficients, load_platform_config
from vdm_estimator.identify.report import KEPT_VALIDATION, CoefReport, coefficients_yaml
from vdm_estimator.identify.validate import (
    LAYOUT,
    Layout,
    Validation,
    adopts,
    apply,
    validate,
    validation_passes,
)

sim_runner = pytest.importorskip("vdm_estimator.sim.runner")
from vdm_estimator.sim import scenarios  # noqa: E402
from vdm_estimator.sim.output import write_flight  # noqa: E402
from vdm_estimator.sim.wind import WindConfig  # noqa: E402

SHORT = Layout(lead_s=45.0, outage_s=25.0, gap_s=10.0, passes=1)


def test_ten_minute_window_gets_two_passes_of_two_outages_after_the_lead() -> None:
    assert validation_passes((15.0, 600.0)) == (
        ((135.0, 120.0), (315.0, 120.0)),
        ((225.0, 120.0), (405.0, 120.0)),  # half a period later
    )
    assert validation_passes((0.0, 239.0)) == ()  # lead + one outage do not fit
    assert validation_passes((0.0, 240.0)) == (((120.0, 120.0),),)  # the second pass does not
    assert LAYOUT.lead_s + LAYOUT.outage_s == 240.0
    assert validation_passes((0.0, 600.0), SHORT)[0][:2] == ((45.0, 25.0), (80.0, 25.0))


def test_adopted_only_when_no_worse_on_every_outage_and_better_on_the_mean() -> None:
    assert adopts((10.0, 20.0), (11.0, 20.0))
    assert not adopts((10.0, 20.0), (10.0, 20.0))  # a tie keeps the priors
    assert not adopts((5.0, 21.0), (10.0, 20.0))  # better mean, worse on one outage
    assert not adopts((math.inf,), (10.0,))  # no solution never wins


def _rep(name: str, value: float, prior: float, sigma: float) -> CoefReport:
    return CoefReport(name, value, 0.01, prior, sigma, 0.01, True)


def test_refused_set_is_written_at_the_priors_with_the_reason() -> None:
    cfg = config("tp2")
    prior = {c.name: c for c in cfg.coefficients}
    reps = [_rep(n, 3.0 * p.value + 0.1, p.value, p.sigma) for n, p in list(prior.items())[:3]]
    v = Validation(((130.0, 120.0),), prior_rms=(50.0,), identified_rms=(80.0,), adopted=False)
    out = apply(reps, v)
    assert [r.written for r in out] == [KEPT_VALIDATION] * 3
    assert all("80.0 m against 50.0 m" in r.rejected for r in out)
    table = yaml.safe_load(coefficients_yaml(out, cfg, "flight.mcap"))["coefficients"]
    for r in out:
        assert table[r.name]["value"] == prior[r.name].value
        assert table[r.name]["sigma"] == prior[r.name].sigma
        assert KEPT_VALIDATION in table[r.name]["source"]
    adopted = dataclasses.replace(v, adopted=True)
    assert [r.written for r in apply(reps, adopted)] == ["identified"] * 3
    assert apply(reps, Validation((), note="too short")) == reps


def test_refused_set_without_priors_gets_the_kinds_generic_ones() -> None:
    cfg = config("tp2")
    generic = {c.name: c for c in generic_coefficients(cfg.kind)}
    name = next(iter(generic))
    rep = CoefReport(name, 1.234, 0.01, math.nan, math.nan, 0.01, True, rejected="validation")
    assert not rep.has_prior and rep.written == KEPT_VALIDATION
    entry = yaml.safe_load(coefficients_yaml([rep], cfg, "f"))["coefficients"][name]
    assert (entry["value"], entry["sigma"]) == (generic[name].value, generic[name].sigma)


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 90-s calm flight, simulated once for the module's navigation tests."""
    folder = tmp_path_factory.mktemp("validate")
    base = scenarios.SCENARIOS["short"]
    sc = dataclasses.replace(
        base, name="validate_calm",
        wind=WindConfig(mean_n=(3.0, -2.0, 0.0), variation=0.0, turbulence="none"),
    )  # fmt: skip
    scenarios.SCENARIOS[sc.name] = sc
    try:
        run = sim_runner.simulate(sc.name, sim_runner.SimSettings(seed=0))
    finally:
        del scenarios.SCENARIOS[sc.name]
    path = folder / "calm.mcap"
    write_flight(run, path)
    return path


def _section(scale: dict[str, float]) -> str:
    """tp2's section with the ``scale``d values written as identify writes an identified one
    (sigma 20 % of the value: the filter trusts them)."""
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())["coefficients"]
    for name, k in scale.items():
        raw[name]["value"] = raw[name]["value"] * k
        raw[name]["sigma"] = 0.2 * abs(raw[name]["value"])
    return yaml.safe_dump({"coefficients": raw})


def test_navigation_refuses_a_section_far_off_and_keeps_an_equal_one_out(flight: Path) -> None:
    assert load_platform_config("tp2")  # the prior config the validation navigates
    bad = validate(flight, "tp2", _section({"C_FT1": 0.3, "C_Fx1": 4.0}), (5.0, 90.0), SHORT)
    assert bad.spans == ((50.0, 25.0),)
    assert all(math.isfinite(x) and x > 0 for x in bad.prior_rms + bad.identified_rms)
    assert bad.identified_rms[0] > bad.prior_rms[0]  # thrust 70 % low: the VDM slows down
    assert bad.adopted is False
    assert "NOT adopted" in bad.summary() and "50+25 s" in bad.summary()
    same = validate(flight, "tp2", _section({}), (5.0, 90.0), SHORT)
    assert same.prior_rms == same.identified_rms  # the same config navigates the same
    assert same.adopted is False  # a tie keeps the priors


def test_a_window_without_gnss_in_its_outages_is_not_validated_and_says_why(
    flight: Path,
) -> None:
    late = Layout(lead_s=200.0, outage_s=25.0, gap_s=10.0, passes=1)  # past the flight's end
    v = validate(flight, "tp2", _section({"C_FT1": 0.5}), (0.0, 400.0), late)
    assert v.adopted is None and "cannot score the outages" in v.note
    assert "no reference sample" in v.note and "not run" in v.summary()
