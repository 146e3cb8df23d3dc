"""The solution's coefficient columns are named in the generated model's order, whatever the
order of the configuration's YAML keys (a config written with sorted keys once labelled the
``coef`` columns in its own order: every plot and diagnosis of it named the wrong terms)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from shared.flightlog import read_flight
from vdm_estimator.config import CONFIG_DIR, load_platform_config
from vdm_estimator.generated import tp2_full
from vdm_estimator.navigate_methods import coef_column_names, navigate_methods
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate


def test_coef_columns_follow_the_model_not_the_yaml(tmp_path: Path) -> None:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    names = list(raw["coefficients"])
    raw["coefficients"] = {k: raw["coefficients"][k] for k in reversed(names)}
    for i, k in enumerate(raw["coefficients"]):
        raw["coefficients"][k]["value"] *= 1.0 + 0.01 * i  # distinct values per name
    cfg_path = tmp_path / "tp2_reversed.yaml"
    cfg_path.write_text(yaml.safe_dump(raw, sort_keys=False))
    cfg = load_platform_config(cfg_path)
    assert cfg.coefficient_names != tp2_full.COEF_NAMES  # the YAML order differs
    assert coef_column_names("tp2") == list(tp2_full.COEF_NAMES)
    flight = tmp_path / "short.mcap"
    write_flight(simulate("short", SimSettings(duration_s=60.0)), flight)
    sol = navigate_methods(read_flight(flight), cfg, [(45.0, 5.0)], ["vdm", "ins"])
    cols = sol.meta["coef_names"]
    coef = sol.methods["vdm"]["coef"]
    first = coef[np.flatnonzero(np.isfinite(coef[:, 0]))[0]]
    prior = {c.name: c.value for c in cfg.coefficients}
    want = np.array([prior[n] for n in cols])
    sigma = np.array([next(c.sigma for c in cfg.coefficients if c.name == n) for n in cols])
    # one epoch in, every column still near its own prior (a column of another coefficient would
    # be many sigmas off); 0.5 sigma: the tp2 config's pitot is disabled, so the hand-over wind
    # is not initialised from it, and the first updates move the coefficients up to 0.23 sigma
    assert np.all(np.abs(first - want) < 0.5 * sigma), (first - want) / sigma
