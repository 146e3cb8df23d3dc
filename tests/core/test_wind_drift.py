"""The mean wind's drift while coasting (``filter.wind_model.coast_mean_per_speed``).

Without GNSS nothing observes the mean wind's drift, so its uncertainty must grow at the
environment's rate: while coasting the mean-wind state is a random walk of
``max(mean_sigma, k |wm|)``; aided it keeps ``mean_sigma``. The mean-wind rows of ``F`` are
zero, so one prediction adds exactly ``sigma^2 dt`` to each mean-wind variance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from vdm_estimator.config import CONFIG_DIR, ConfigError, load_platform_config
from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.initialise import initial_state
from vdm_estimator.platforms import load_platform

from .conventional import Nav

DT = 0.01


def _config(tmp: Path, k: float | None) -> Path:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    wm = raw["filter"]["wind_model"]
    if k is None:
        del wm["coast_mean_per_speed"]
    else:
        wm["coast_mean_per_speed"]["value"] = k
    p = tmp / "tp2_drift.yaml"
    p.write_text(yaml.safe_dump(raw, sort_keys=False))
    return p


def _variance_growth(cfg_path: Path | str, wind_ne: tuple[float, float], coasting: bool,
                     reduced: bool = False) -> np.ndarray:  # fmt: skip
    """Growth of the two mean-wind variances over one prediction of ``DT``."""
    cfg = load_platform_config(cfg_path)
    pl = load_platform(cfg, reduced=reduced)
    u = np.array([0.6, 0.05, -0.1, 0.02])
    x, P = initial_state(pl, Nav(), u, omega_b=np.array([0.05, 0.02, 0.1]), tas=22.0)
    sx, sdx = pl.layout.sx("wind_mean"), pl.layout.sdx("wind_mean")
    x[sx] = wind_ne
    ekf = EKF(pl, x, P)
    ekf.coasting = coasting
    before = np.diag(ekf.P)[sdx].copy()
    ekf.predict(u, DT)
    return np.diag(ekf.P)[sdx] - before


@pytest.mark.parametrize("reduced", [False, True])
def test_coasting_mean_wind_drifts_with_its_strength(reduced: bool) -> None:
    cfg = load_platform_config("tp2")
    k, floor = cfg.tuning.wind.coast_mean_per_speed, cfg.tuning.wind.mean_sigma
    assert k > 0
    grown = _variance_growth("tp2", (6.0, -8.0), coasting=True, reduced=reduced)
    np.testing.assert_allclose(grown, (10.0 * k) ** 2 * DT, rtol=1e-9)
    aided = _variance_growth("tp2", (6.0, -8.0), coasting=False, reduced=reduced)
    np.testing.assert_allclose(aided, floor**2 * DT, rtol=1e-9)
    calm = _variance_growth("tp2", (0.0, 0.0), coasting=True, reduced=reduced)
    np.testing.assert_allclose(calm, floor**2 * DT, rtol=1e-9)  # never below mean_sigma


def test_without_the_key_the_mean_wind_keeps_mean_sigma(tmp_path: Path) -> None:
    path = _config(tmp_path, None)
    cfg = load_platform_config(path)
    assert cfg.tuning.wind.coast_mean_per_speed == 0.0
    assert load_platform(cfg).coast_noise is None
    grown = _variance_growth(path, (6.0, -8.0), coasting=True)
    np.testing.assert_allclose(grown, cfg.tuning.wind.mean_sigma**2 * DT, rtol=1e-9)


def test_a_negative_drift_rate_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="coast_mean_per_speed"):
        load_platform_config(_config(tmp_path, -0.01))
