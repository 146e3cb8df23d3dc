"""Shared fixtures: platform configs and synthetic flights (module-cached, deterministic)."""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from id_synth import make_flight  # noqa: E402

from vdm_estimator.config import PlatformConfig, load_platform_config  # noqa: E402
from vdm_estimator.identify.preprocess import FlightInputs  # noqa: E402


@cache
def config(name: str) -> PlatformConfig:
    return load_platform_config(name)


@cache
def flight(name: str, duration_s: float = 60.0, seed: int = 1, beta: float = 1.0) -> FlightInputs:
    return make_flight(config(name), duration_s, seed=seed, beta_excite=beta)
