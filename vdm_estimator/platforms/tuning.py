"""Estimator tuning keys beyond :class:`~vdm_estimator.config.FilterConfig` (``docs/estimator.md``).

The typed loader (``vdm_estimator/config.py``, not owned by the estimator) ignores keys it does
not know, so these optional keys live in the platform YAML's ``filter:`` section and are read
here, with the same ``{value, unit, description}`` leaf convention and the defaults below when a
key is absent:

- ``filter.wind_model.vertical_sigma`` [m/s], ``filter.wind_model.vertical_tau_s`` [s]: the
  vertical wind is a first-order Gauss-Markov process about zero (stationary 1-sigma and time
  constant of the vertical turbulence); ``vertical_tau_s <= 0`` keeps the random walk of
  ``filter.process_noise.wind``.
- ``filter.wind_model.horizontal_sigma`` [m/s], ``horizontal_tau_s`` [s]: the horizontal wind
  is Gauss-Markov (gust sigma, gust time constant) about the mean-wind state ``wind_mean``
  (N, E), a random walk of ``mean_sigma`` [m/s/sqrt(s)] with its uncertainty in ``P``;
  ``horizontal_tau_s <= 0``: the wind is a random walk of ``filter.process_noise.wind``
  (``wind_mean`` then unused, decoupled).
- ``filter.wind_model.coast_sigma`` [m/s/sqrt(s)], ``coast_after_s`` [s]: horizontal wind drive
  used once no GNSS sample has been accepted for ``coast_after_s``, capped at the aided drive.
  The TP2 and ConcordeS defaults set it equal to the gust drive ``sqrt(2 sigma^2 / tau)``, i.e. the
  gusts stay free while coasting (round 3 in ``docs/estimator.md``: freezing them, 0.05, pushed
  the gust-induced side force into the yaw); a random-walk wind keeps its own noise.
- ``filter.coefficient_model.tau_s`` [s]: coefficient dynamics (:class:`CoefficientModel`).
- ``filter.health.*``: limits of the integrity monitor (``core/health.py`` HealthLimits).
- ``filter.recovery.*``: the sensor-rejection recovery policy (:class:`RecoveryPolicy`).
- ``filter.init.bias_w_sigma_max`` [rad/s]: cap on the 1-sigma of the gyro bias handed over by
  the conventional filter (its rows and columns of the initial covariance are scaled down, which
  keeps it positive definite); ``0`` or absent: no cap. Why: the VDM's side-force model lacks the
  control side force of a real airframe, so in long turns the lateral accelerometer keeps
  pulling the yaw one way and a loose gyro bias integrates that pull (rtf14: 0 -> 60 deg/h
  against a true 0.8 deg/h).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

from vdm_estimator.core.health import HealthLimits


@dataclass(frozen=True)
class WindModel:
    """Vertical wind Gauss-Markov: stationary sigma [m/s], time constant [s] (<= 0: random walk)."""

    vertical_sigma: float = 1.0
    vertical_tau_s: float = 2.0
    horizontal_sigma: float = 1.5
    horizontal_tau_s: float = 8.0
    mean_sigma: float = 0.05  # random walk of the mean horizontal wind state [m/s/sqrt(s)]
    coast_sigma: float = 0.05  # horizontal wind random walk without GNSS aiding [m/s/sqrt(s)]
    coast_after_s: float = 1.0  # aiding lost this long -> coast_sigma [s]

    @property
    def horizontal_psd(self) -> float:
        """White-noise PSD of the horizontal Gauss-Markov drive [(m/s)^2/s]."""
        return 2.0 * self.horizontal_sigma**2 / self.horizontal_tau_s

    @property
    def vertical_psd(self) -> float:
        """White-noise PSD of the Gauss-Markov drive, ``2 sigma^2 / tau`` [(m/s)^2/s]."""
        return 2.0 * self.vertical_sigma**2 / self.vertical_tau_s


@dataclass(frozen=True)
class RecoveryPolicy:
    """After ``after_s`` [s] of consecutive gate rejections of a GNSS stream, its observed
    block (position for ``gnss_pos``, velocity for ``gnss_vel``) is decorrelated and inflated to
    the innovation and the sample fused with the gate off; ``after_s <= 0`` disables it."""

    after_s: float = 5.0


@dataclass(frozen=True)
class CoefficientModel:
    """Coefficient dynamics (``filter.coefficient_model``). ``tau_s > 0``: first-order
    Gauss-Markov toward the a-priori value with the a-priori sigma as stationary sigma, ``c_dot =
    -(c - c0) / tau + n``, ``E[n n] = 2 sigma0^2 / tau`` (a direction the flight does not excite
    returns to its prior, value and sigma); ``tau_s <= 0``: the random walk of
    ``process_noise.coef_rel``. Either way, while coasting the coefficients are held (no drift, no
    noise) and are consider states: updates use them with their covariance but do not change
    them (Schmidt-Kalman), so the IMU alone cannot steer them."""

    tau_s: float = 0.0


@dataclass(frozen=True)
class InitCaps:
    """Caps on the initial covariance handed over by the conventional filter (0: none)."""

    bias_w_sigma_max: float = 0.0  # [rad/s]


@dataclass(frozen=True)
class Tuning:
    """All optional estimator tuning of one platform configuration."""

    wind: WindModel = WindModel()
    recovery: RecoveryPolicy = RecoveryPolicy()
    init: InitCaps = InitCaps()
    coef: CoefficientModel = CoefficientModel()
    health: HealthLimits = HealthLimits()


def _leaf(node: dict[str, Any], key: str, default: float, where: str) -> float:
    if key not in node:
        return default
    leaf = node[key]
    v = leaf.get("value") if isinstance(leaf, dict) else None
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ValueError(f"{where}.{key}: expected a mapping with a finite numeric 'value'")
    return float(v)


@lru_cache(maxsize=16)
def load_tuning(path: str) -> Tuning:
    """Optional tuning keys of the platform YAML at ``path`` (defaults where absent)."""
    p = Path(path)
    if not p.is_file():
        return Tuning()
    doc = yaml.safe_load(p.read_text()) or {}
    filt = doc.get("filter") or {}
    wm = filt.get("wind_model") or {}
    rc = filt.get("recovery") or {}
    ini = filt.get("init") or {}
    d_w, d_r = WindModel(), RecoveryPolicy()
    wind = WindModel(
        _leaf(wm, "vertical_sigma", d_w.vertical_sigma, f"{path}: filter.wind_model"),
        _leaf(wm, "vertical_tau_s", d_w.vertical_tau_s, f"{path}: filter.wind_model"),
        _leaf(wm, "horizontal_sigma", d_w.horizontal_sigma, f"{path}: filter.wind_model"),
        _leaf(wm, "horizontal_tau_s", d_w.horizontal_tau_s, f"{path}: filter.wind_model"),
        _leaf(wm, "mean_sigma", d_w.mean_sigma, f"{path}: filter.wind_model"),
        _leaf(wm, "coast_sigma", d_w.coast_sigma, f"{path}: filter.wind_model"),
        _leaf(wm, "coast_after_s", d_w.coast_after_s, f"{path}: filter.wind_model"),
    )
    rec = RecoveryPolicy(_leaf(rc, "after_s", d_r.after_s, f"{path}: filter.recovery"))
    if wind.vertical_sigma < 0:
        raise ValueError(f"{path}: filter.wind_model.vertical_sigma must be >= 0")
    caps = InitCaps(_leaf(ini, "bias_w_sigma_max", 0.0, f"{path}: filter.init"))
    if caps.bias_w_sigma_max < 0:
        raise ValueError(f"{path}: filter.init.bias_w_sigma_max must be >= 0")
    cm = filt.get("coefficient_model") or {}
    coef = CoefficientModel(_leaf(cm, "tau_s", 0.0, f"{path}: filter.coefficient_model"))
    return Tuning(
        wind, rec, caps, coef, _health(filt.get("health") or {}, f"{path}: filter.health")
    )


def _health(node: dict[str, Any], where: str) -> HealthLimits:
    """``filter.health`` leaves over the :class:`HealthLimits` defaults (``every`` an integer)."""
    d = HealthLimits()
    vals: dict[str, Any] = {}
    for f in fields(HealthLimits):
        v = _leaf(node, f.name, float(getattr(d, f.name)), where)
        if v < 0:
            raise ValueError(f"{where}.{f.name}: must be >= 0, got {v}")
        vals[f.name] = max(1, int(v)) if f.name == "every" else v
    return HealthLimits(**vals)
