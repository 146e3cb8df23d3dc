"""Wind: a slowly varying mean plus Dryden turbulence (MIL-F-8785C forms), vectorised.

The gust is generated on the integration grid by filtering white noise through the Dryden shaping
filters (bilinear discretisation) for a nominal airspeed; the longitudinal filter is applied to
North, the lateral form to East and the vertical form to Down (a simplification: the gust field
is not rotated with the course). Levels follow Beard & McLain's low-altitude table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.signal import bilinear, lfilter

#: (sigma_u = sigma_v, sigma_w) [m/s] and (L_u = L_v, L_w) [m] per level
LEVELS: dict[str, tuple[float, float, float, float]] = {
    "none": (0.0, 0.0, 200.0, 50.0),
    "light": (1.06, 0.7, 200.0, 50.0),
    "moderate": (2.12, 1.4, 200.0, 50.0),
}


@dataclass(frozen=True)
class WindConfig:
    """Mean wind ``mean_n`` (3,) [m/s] varying by ``variation`` [m/s] (per horizontal axis) with
    period ``period_s``; turbulence level (a key of :data:`LEVELS`)."""

    mean_n: tuple[float, float, float] = (4.0, -2.0, 0.0)
    variation: float = 1.5
    period_s: float = 900.0
    turbulence: str = "light"

    def __post_init__(self) -> None:
        if self.turbulence not in LEVELS:
            raise ValueError(
                f"wind.turbulence: unknown level {self.turbulence!r}; known: {', '.join(LEVELS)}"
            )
        if not self.period_s > 0.0:
            raise ValueError(f"wind.period_s must be > 0, got {self.period_s}")


def _dryden_u(sigma: float, Lu: float, V: float, fs: float) -> tuple[np.ndarray, np.ndarray]:
    k = sigma * math.sqrt(2.0 * Lu / (math.pi * V))
    b, a = bilinear([k], [Lu / V, 1.0], fs)
    return np.asarray(b), np.asarray(a)


def _dryden_vw(sigma: float, Lv: float, V: float, fs: float) -> tuple[np.ndarray, np.ndarray]:
    k = sigma * math.sqrt(Lv / (math.pi * V))
    tau = Lv / V
    num = [k * math.sqrt(3.0) * tau, k]
    den = [tau * tau, 2.0 * tau, 1.0]
    b, a = bilinear(num, den, fs)
    return np.asarray(b), np.asarray(a)


def mean_wind(cfg: WindConfig, t: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Mean wind [m/s], shape (len(t), 3): ``mean + variation * sin(2 pi t / period + phase)``."""
    w = np.tile(np.asarray(cfg.mean_n, dtype=float), (len(t), 1))
    om = 2.0 * math.pi / cfg.period_s
    w[:, 0] += cfg.variation * np.sin(om * t + phase[0])
    w[:, 1] += cfg.variation * np.sin(0.7 * om * t + phase[1])
    return w


def wind_series(cfg: WindConfig, n: int, dt: float, airspeed: float,
                rng: np.random.Generator) -> np.ndarray:  # fmt: skip
    """Wind w_n [m/s] on the grid ``t_k = k dt``, k = 0..n-1, shape (n, 3).

    The Dryden spectra are one-sided in omega (their integral over [0, inf) is sigma^2), so the
    driving white noise has two-sided density pi: ``N(0, 1) sqrt(pi / dt)``; the output has the
    standard deviations ``sigma_u, sigma_v, sigma_w`` (tested)."""
    su, sw, Lu, Lw = LEVELS[cfg.turbulence]
    t = np.arange(n) * dt
    phase = rng.uniform(0.0, 2.0 * math.pi, 2)
    w = mean_wind(cfg, t, phase)
    if su == 0.0 and sw == 0.0:
        return w
    fs = 1.0 / dt
    warm = int(20.0 * Lu / airspeed * fs)  # settle the filters before t = 0
    white = rng.standard_normal((n + warm, 3)) * math.sqrt(math.pi / dt)
    for axis, (b, a) in enumerate(
        (_dryden_u(su, Lu, airspeed, fs), _dryden_vw(su, Lu, airspeed, fs),
         _dryden_vw(sw, Lw, airspeed, fs))
    ):  # fmt: skip
        w[:, axis] += lfilter(b, a, white[:, axis])[warm:]
    return w


def direction_from_deg(cfg: WindConfig) -> float:
    """Direction the mean wind blows from [deg, clockwise from North, 0..360); 0 (a North wind)
    for a calm mean."""
    n, e = cfg.mean_n[0], cfg.mean_n[1]
    if math.hypot(n, e) == 0.0:
        return 0.0
    return math.degrees(math.atan2(-e, -n)) % 360.0


def with_overrides(cfg: WindConfig, speed: float | None = None, dir_from_deg: float | None = None,
                   turbulence: str | None = None) -> WindConfig:  # fmt: skip
    """``cfg`` with a new horizontal mean speed [m/s] and/or direction (blowing from, [deg]) and/or
    turbulence level; ``None`` keeps the scenario's. The slow variation scales with the speed
    (``variation / |mean|`` kept; unchanged when the scenario's mean is calm)."""
    level = cfg.turbulence if turbulence is None else turbulence
    if speed is None and dir_from_deg is None:
        return replace(cfg, turbulence=level)
    n, e, d = cfg.mean_n
    old = math.hypot(n, e)
    V = old if speed is None else speed
    psi = math.radians(direction_from_deg(cfg) if dir_from_deg is None else dir_from_deg)
    variation = cfg.variation * V / old if old > 0.0 else cfg.variation
    return WindConfig((-V * math.cos(psi), -V * math.sin(psi), d), variation, cfg.period_s, level)
