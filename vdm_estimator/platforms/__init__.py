"""Platform plug-ins: one small class per generated VDM model (airframe kind).

``PLATFORMS`` is the registry (model name -> class); the contract test runs over every entry.
A configuration reaches its class through its kind (``PlatformConfig.model``), so any
``platform.name`` works.
"""

from __future__ import annotations

from vdm_estimator.config import PlatformConfig
from vdm_estimator.platforms.base import VdmPlatform
from vdm_estimator.platforms.concordes import ConcordeS
from vdm_estimator.platforms.tp2 import Tp2

PLATFORMS: dict[str, type[VdmPlatform]] = {cls.name: cls for cls in (Tp2, ConcordeS)}


def platform_class(name: str) -> type[VdmPlatform]:
    """Registered platform class of model ``name`` (KeyError listing the known ones)."""
    if name not in PLATFORMS:
        raise KeyError(f"unknown platform {name!r}; registered: {sorted(PLATFORMS)}")
    return PLATFORMS[name]


def load_platform(cfg: PlatformConfig, reduced: bool = False) -> VdmPlatform:
    """The platform of configuration ``cfg`` (by its kind's model, ``cfg.model``) in the full
    or reduced layout; ConfigError when the config does not fit that model."""
    from vdm_estimator.config_model import check_model

    return platform_class(check_model(cfg).model).load(cfg, reduced)


__all__ = ["PLATFORMS", "VdmPlatform", "load_platform", "platform_class"]
