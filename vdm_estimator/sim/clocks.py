"""Autopilot clock (offset, drift, stamp jitter) and PX4-like clock-sync samples.

The autopilot runs on its own clock ``t_ap = offset + (1 + drift) t`` (t: seconds of GPS time
since the flight start). It ticks at ``rate_hz`` of its own clock, so in GPS time the ticks are
slightly off the nominal period; the simulation applies each tick at the nearest integration step
and stamps the raw command with the autopilot time of that instant plus jitter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

Arr = np.ndarray


@dataclass(frozen=True)
class ApClock:
    """``offset_s`` (autopilot time at the flight start), ``drift`` (fraction, 1e-6 = 1 ppm),
    ``rate_hz`` (tick rate), ``jitter_s`` (1-sigma stamp jitter)."""

    offset_s: float
    drift: float
    rate_hz: float
    jitter_s: float

    def ap_time_s(self, t_s: np.ndarray) -> np.ndarray:
        """Autopilot time [s] at GPS times ``t_s`` [s since start]."""
        return self.offset_s + (1.0 + self.drift) * t_s


def make_clock(cfg: dict[str, Any], rng: np.random.Generator) -> ApClock:
    """Draw an autopilot clock: offset uniform in [10 s, offset_s_max], drift uniform within
    +/- drift_ppm_max."""
    om = float(cfg["offset_s_max"])
    dm = float(cfg["drift_ppm_max"]) * 1e-6
    return ApClock(
        offset_s=float(rng.uniform(min(10.0, om), om)),
        drift=float(rng.uniform(-dm, dm)),
        rate_hz=float(cfg["rate_hz"]),
        jitter_s=float(cfg["jitter_sigma_s"]),
    )


def tick_steps(clock: ApClock, n_steps: int, dt: float) -> np.ndarray:
    """Boolean (n_steps + 1,): integration steps at which the autopilot ticks."""
    period = 1.0 / clock.rate_hz
    t_end = n_steps * dt
    m0 = math.ceil(clock.offset_s / period)
    m1 = math.floor(clock.ap_time_s(np.array([t_end]))[0] / period)
    t_gps = (np.arange(m0, m1 + 1) * period - clock.offset_s) / (1.0 + clock.drift)
    steps = np.clip(np.rint(t_gps / dt).astype(np.int64), 0, n_steps)
    tick = np.zeros(n_steps + 1, dtype=np.bool_)
    tick[steps] = True
    tick[0] = True  # the autopilot is running when the flight starts
    return tick


def stamp_ap_ns(clock: ApClock, t_s: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Autopilot stamps [ns] of events at GPS times ``t_s`` [s], with jitter."""
    t_ap = clock.ap_time_s(t_s) + clock.jitter_s * rng.standard_normal(len(t_s))
    return np.rint(t_ap * 1e9).astype(np.int64)


def time_sync_samples(clock: ApClock, duration_s: float, cfg: dict[str, Any],
                      rng: np.random.Generator) -> tuple[Arr, Arr, Arr]:  # fmt: skip
    """Clock-pair samples at ``cfg['rate_hz']``: (GPS time [s], autopilot time [ns], arrival [s]).

    Each pair has a 1-sigma error ``cfg['sigma_s']`` (like PX4 TIMESYNC's round-trip estimate)."""
    period = 1.0 / float(cfg["rate_hz"])
    t = np.arange(0.0, duration_s, period) + rng.uniform(0.0, 0.05 * period, 1)[0]
    t = t[t <= duration_s]
    t_ap = clock.ap_time_s(t) + float(cfg["sigma_s"]) * rng.standard_normal(len(t))
    lo, hi = cfg["latency_s"]
    arrival = t + rng.uniform(float(lo), float(hi), len(t))
    return t, np.rint(t_ap * 1e9).astype(np.int64), arrival
