"""Sign-constrained coefficients (config ``sign``): parsed, validated, kept by the filter."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from vdm_estimator.config import ConfigError, load_platform_config
from vdm_estimator.platforms import load_platform
from vdm_estimator.platforms.base import SIGN_MARGIN


def _config_with(tmp_path: Path, name: str, **leaf: object) -> Path:
    doc = yaml.safe_load(Path(load_platform_config("tp2").path).read_text())
    doc["coefficients"][name].update(leaf)
    p = tmp_path / "tp2_sign.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def test_sign_is_read_and_bad_signs_are_named(tmp_path: Path) -> None:
    cfg = load_platform_config("tp2")
    signs = {c.name: c.sign for c in cfg.coefficients}
    assert signs["C_Mx_wx"] == -1 and signs["C_My_wy"] == -1 and signs["C_FT1"] == 0
    with pytest.raises(ConfigError, match=r"coefficients\.C_Mx_wx.*'sign'"):
        load_platform_config(str(_config_with(tmp_path, "C_Mx_wx", sign=2)))
    with pytest.raises(ConfigError, match=r"coefficients\.C_FT1.*contradicts"):
        load_platform_config(str(_config_with(tmp_path, "C_FT1", sign=-1)))


def test_filter_keeps_a_damping_derivative_negative() -> None:
    # Given the full TP2 layout and a state whose roll damping was pushed positive
    cfg = load_platform_config("tp2")
    pl = load_platform(cfg)
    x = np.zeros(pl.n_x)
    sl = pl.layout.sx("coef")
    names = pl.model.coef_names
    prior = {c.name: c.value for c in cfg.coefficients}
    x[sl] = [prior[n] for n in names]
    i, j = names.index("C_Mx_wx"), names.index("C_FT1")
    x[sl.start + i] = 0.2
    x[sl.start + j] = -5.0  # unconstrained: left alone
    # When the platform constrains it
    pl.constrain(x)
    # Then it sits at its bound on the negative side (SIGN_MARGIN of the prior magnitude)
    assert x[sl.start + i] == pytest.approx(-SIGN_MARGIN * abs(prior["C_Mx_wx"]))
    assert x[sl.start + j] == -5.0
