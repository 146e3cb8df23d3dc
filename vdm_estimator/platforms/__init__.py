"""Platform plug-ins: one small class per airframe over its generated VDM modules.

``PLATFORMS`` is the registry (name -> class); the contract test runs over every entry.
"""

from __future__ import annotations

from vdm_estimator.config import PlatformConfig
from vdm_estimator.platforms.base import VdmPlatform
from vdm_estimator.platforms.concordes import ConcordeS
from vdm_estimator.platforms.tp2 import Tp2

PLATFORMS: dict[str, type[VdmPlatform]] = {cls.name: cls for cls in (Tp2, ConcordeS)}


def platform_class(name: str) -> type[VdmPlatform]:
    """Registered platform class of ``name`` (KeyError listing the known ones)."""
    if name not in PLATFORMS:
        raise KeyError(f"unknown platform {name!r}; registered: {sorted(PLATFORMS)}")
    return PLATFORMS[name]


def load_platform(cfg: PlatformConfig, reduced: bool = False) -> VdmPlatform:
    """The platform of configuration ``cfg`` (by ``cfg.name``) in the full or reduced layout."""
    return platform_class(cfg.name).load(cfg, reduced)


__all__ = ["PLATFORMS", "VdmPlatform", "load_platform", "platform_class"]
