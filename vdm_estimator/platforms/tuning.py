"""Estimator tuning of a platform (``PlatformConfig.tuning``; keys documented in
:mod:`vdm_estimator.tuning`, read by the one typed loader :mod:`vdm_estimator.config`)."""

from __future__ import annotations

from vdm_estimator.config import load_platform_config
from vdm_estimator.tuning import CoefficientModel, InitCaps, RecoveryPolicy, Tuning, WindModel


def load_tuning(path: str) -> Tuning:
    """The tuning of the platform config at ``path`` (a thin accessor of ``cfg.tuning``)."""
    return load_platform_config(path).tuning


__all__ = ["CoefficientModel", "InitCaps", "RecoveryPolicy", "Tuning", "WindModel", "load_tuning"]
