"""Sensitivity options of the simulator (wind, turbulence, GNSS latency, coefficient error).

Each option has a checker used by :class:`~vdm_estimator.sim.runner.SimSettings` (errors name the
setting) and an ``argparse`` type used by ``vdmnav simulate`` (errors name the flag and value).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from vdm_estimator.sim.config import MAX_FRACTION
from vdm_estimator.sim.wind import LEVELS

MAX_WIND_SPEED = 30.0  # [m/s] beyond this neither platform can hold its course
MAX_GNSS_LATENCY_S = 2.0  # [s]


def check_wind_speed(v: float, where: str = "wind_speed") -> float:
    """A mean wind speed [m/s] in ``[0, MAX_WIND_SPEED]``."""
    if not (math.isfinite(v) and 0.0 <= v <= MAX_WIND_SPEED):
        raise ValueError(f"{where}: mean wind speed {v!r} m/s outside [0, {MAX_WIND_SPEED}]")
    return float(v)


def check_wind_dir(d: float, where: str = "wind_dir_deg") -> float:
    """A wind direction (where the wind blows from) [deg], finite; returned in [0, 360)."""
    if not math.isfinite(d):
        raise ValueError(f"{where}: wind direction {d!r} deg is not a finite number")
    return float(d) % 360.0


def check_turbulence(level: str, where: str = "turbulence") -> str:
    """A Dryden turbulence level, a key of :data:`vdm_estimator.sim.wind.LEVELS`."""
    if level not in LEVELS:
        raise ValueError(f"{where}: unknown turbulence level {level!r}; known: {', '.join(LEVELS)}")
    return level


def check_latency(mean_s: float, max_s: float | None, where: str = "gnss_latency_s") -> None:
    """GNSS latency mean and optional maximum [s]: ``0 <= mean <= max <= MAX_GNSS_LATENCY_S``."""
    if not (math.isfinite(mean_s) and 0.0 <= mean_s <= MAX_GNSS_LATENCY_S):
        raise ValueError(f"{where}: mean latency {mean_s!r} s outside [0, {MAX_GNSS_LATENCY_S}]")
    if max_s is not None and not (math.isfinite(max_s) and mean_s <= max_s <= MAX_GNSS_LATENCY_S):
        raise ValueError(
            f"{where}: maximum latency {max_s!r} s outside [mean {mean_s}, {MAX_GNSS_LATENCY_S}]"
        )
    if mean_s == 0.0 and max_s not in (None, 0.0):
        raise ValueError(f"{where}: a zero mean latency needs a zero maximum, got {max_s!r} s")


def check_coef_error(f: float, where: str = "perturbation") -> float:
    """A relative coefficient error in ``[0, MAX_FRACTION]``."""
    if not (math.isfinite(f) and 0.0 <= f <= MAX_FRACTION):
        raise ValueError(f"{where}: coefficient error {f!r} outside [0, {MAX_FRACTION}]")
    return float(f)


def _flag(name: str, check: Callable[[float, str], float]) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: expected a number, got {text!r}") from None
        try:
            return check(v, name)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


wind_speed_arg = _flag("--wind-speed", check_wind_speed)
wind_dir_arg = _flag("--wind-dir", check_wind_dir)
coef_error_arg = _flag("--coef-error", check_coef_error)


def turbulence_arg(text: str) -> str:
    """``argparse`` type of ``--turbulence``."""
    try:
        return check_turbulence(text, "--turbulence")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def latency_arg(text: str) -> tuple[float, float | None]:
    """``argparse`` type of ``--gnss-latency-ms MEAN[:MAX]`` -> (mean [s], max [s] or None)."""
    parts = text.split(":")
    try:
        if len(parts) > 2:
            raise ValueError
        vals = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--gnss-latency-ms: expected MEAN or MEAN:MAX in ms, got {text!r}"
        ) from None
    mean_s, max_s = vals[0] / 1e3, (vals[1] / 1e3 if len(vals) == 2 else None)
    try:
        check_latency(mean_s, max_s, "--gnss-latency-ms")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{exc} (given {text!r} ms)") from None
    return mean_s, max_s
