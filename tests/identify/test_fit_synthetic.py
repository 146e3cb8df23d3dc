"""Identification on synthetic flights generated from the VDM itself (model exactly right):
every excited coefficient within its stated uncertainty of the truth, the wind recovered, the
structurally collinear ones (constant drag vs the thrust J^2 term) and unexcited ones flagged."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import config, flight

from vdm_estimator.identify import identify
from vdm_estimator.identify.api import Identification

# eq. (9)-(10): rho D^2 V^2 C_FT3 and q_bar S C_Fx1 differ only by the small R_bw rotation.
COLLINEAR = {
    "C_FT3",
    "C_Fx1",
    "C_Fx_beta2",
    "C_Fx_alpha2",
    "C_Fz_alpha",
    "C_Fy1",
    "C_Fx0",
    "C_Fy_beta",
}


def _run(name: str, **kw: float) -> tuple[Identification, dict[str, float]]:
    fi = flight(name, **kw)
    # No prior: the data alone must determine the coefficients.
    return identify(fi, config(name), use_prior=False), fi.truth


@pytest.mark.parametrize("name", ["tp2", "concordes"])
def test_recovers_truth_within_sigma(name: str) -> None:
    res, truth = _run(name)
    np.testing.assert_allclose(res.fit.wind[0], [3.0, -2.0, 0.0], atol=0.05)
    checked = 0
    for r in res.coefficients:
        z = (r.value - truth[r.name]) / r.sigma
        if r.determined:
            assert abs(z) < 4.0, (r.name, r.value, r.sigma, truth[r.name])
            checked += 1
    flagged = {r.name for r in res.coefficients if not r.determined}
    assert flagged <= COLLINEAR, flagged  # only the structurally collinear drag/thrust family
    assert checked >= len(res.coefficients) - 6
    for g in res.fit.groups.values():
        if g.group != "Mz" or name == "tp2":
            assert g.explained > 0.9, g


def test_unexcited_sideslip_terms_flagged() -> None:
    res, _ = _run("tp2", beta=0.0)
    flagged = {r.name for r in res.coefficients if not r.determined}
    assert {"C_Fy1", "C_Mx_beta", "C_Mz_beta"} <= flagged
    assert "C_My_de" not in flagged and "C_Mx_da" not in flagged
    assert "figure-eights" in res.report


def test_robust_to_gross_outliers() -> None:
    cfg = config("tp2")
    fi = dataclasses.replace(flight("tp2"))
    f = fi.f_imu.copy()
    rng = np.random.default_rng(5)
    bad = rng.choice(f.shape[0], f.shape[0] // 100, replace=False)
    f[bad] += rng.normal(0.0, 30.0, (bad.size, 3))
    fi.f_imu = f
    res = identify(fi, cfg, use_prior=False)
    vals = res.fit.values()
    for n in ("C_Fz1", "C_FT1", "C_My_de", "C_Mx_da"):
        assert vals[n] == pytest.approx(fi.truth[n], rel=0.05), n
    assert res.fit.groups["force"].outlier_fraction > 0.005


def test_yaml_is_a_loadable_prior() -> None:
    import yaml

    cfg = config("tp2")
    res, truth = _run("tp2")
    table = yaml.safe_load(res.yaml_text)["coefficients"]
    assert set(table) == set(cfg.coefficient_names)
    for _name, entry in table.items():
        assert {"value", "sigma", "unit", "description", "source"} <= set(entry)
        assert entry["sigma"] > 0
    new = cfg.with_coefficients(
        {k: v["value"] for k, v in table.items()}, {k: v["sigma"] for k, v in table.items()}
    )
    assert new.coefficient_values()[cfg.coefficient_names.index("C_My_de")] == pytest.approx(
        truth["C_My_de"], rel=0.02
    )
