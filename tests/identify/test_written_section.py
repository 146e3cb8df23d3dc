"""The written ``coefficients:`` section (issue 14, section 3): a coefficient the flight does not
determine keeps exactly the config's a-priori value and sigma, an estimate on the wrong side of
its ``sign`` is not written as identified, every ``sign`` field is kept, and the section
replaces the config's as is (``load_platform_config`` reads it back)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest
import yaml
from conftest import config
from id_synth import make_flight

from vdm_estimator.config import CONFIG_DIR, PlatformConfig, load_platform_config
from vdm_estimator.identify import identify
from vdm_estimator.identify.api import Identification

#: the synthetic flight's truth puts the lift slope on the wrong side of its ``sign: -1``
FLIPPED = {"C_Fz_alpha": 1.5}
#: without sideslip excitation these cannot be determined
UNEXCITED = ("C_Fy1", "C_Mx_beta", "C_Mz_beta")


@cache
def _identified() -> Identification:
    """tp2 with its priors, on a 60 s flight without sideslip whose lift slope is positive."""
    truth_cfg = config("tp2").with_coefficients(FLIPPED)
    fi = make_flight(truth_cfg, 60.0, seed=3, beta_excite=0.0)
    return identify(fi, config("tp2"))


def _table() -> dict[str, dict[str, object]]:
    table = yaml.safe_load(_identified().yaml_text)["coefficients"]
    assert isinstance(table, dict)
    return table


def _replace_section(tmp_path: Path, table: dict[str, dict[str, object]]) -> PlatformConfig:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    raw["coefficients"] = table
    path = tmp_path / "identified.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return load_platform_config(path)


def test_undetermined_keep_prior_value_and_sigma() -> None:
    reps = {r.name: r for r in _identified().coefficients}
    table = _table()
    prior = {c.name: c for c in config("tp2").coefficients}
    kept = [n for n, r in reps.items() if r.written == "kept prior"]
    assert set(UNEXCITED) <= set(kept), {n: reps[n].reason for n in UNEXCITED}
    for name in kept:
        assert not reps[name].determined
        assert table[name]["value"] == prior[name].value, name
        assert table[name]["sigma"] == prior[name].sigma, name
        assert "kept prior" in str(table[name]["source"])
    identified = [n for n, r in reps.items() if r.written == "identified"]
    assert "C_My_de" in identified and "C_Mx_da" in identified
    for name in identified:  # the flight's estimate (floored sigma), not the prior
        assert table[name]["value"] == pytest.approx(reps[name].value, rel=1e-5), name
    assert "kept prior" in _identified().report


def test_sign_violation_keeps_prior() -> None:
    r = {r.name: r for r in _identified().coefficients}["C_Fz_alpha"]
    assert r.value > 0 and r.sign == -1  # the data pull the slope to the truth's side
    assert r.sign_violated and not r.determined and r.written == "sign violated"
    entry = _table()["C_Fz_alpha"]
    prior = {c.name: c for c in config("tp2").coefficients}["C_Fz_alpha"]
    assert (entry["value"], entry["sigma"], entry["sign"]) == (prior.value, prior.sigma, -1)
    assert "sign violated" in str(entry["source"])
    assert "sign violated" in _identified().report


def test_sign_fields_kept_and_section_loads_back(tmp_path: Path) -> None:
    table = _table()
    cfg = config("tp2")
    assert list(table) == list(cfg.coefficient_names)
    signed = [c for c in cfg.coefficients if c.sign]
    assert len(signed) >= 5
    for c in cfg.coefficients:
        assert table[c.name].get("sign", 0) == c.sign, c.name
    new = _replace_section(tmp_path, table)
    assert new.coefficient_names == cfg.coefficient_names
    for c in new.coefficients:
        assert (c.value, c.sigma, c.sign) == (
            table[c.name]["value"],
            table[c.name]["sigma"],
            table[c.name].get("sign", 0),
        ), c.name
