"""Standard scenarios: the paper's flights (``rtf14``, ``rtf15``, ``off13``, ``delta``) and short
ones for tests. Outages are (start [s after t0], duration [s]) as ``FlightInfo.outages``."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim import missions as ms
from vdm_estimator.sim.wind import WindConfig

HOME_LAT_DEG, HOME_LON_DEG, GROUND_H = 46.5197, 6.5660, 450.0
T0_GPS_S = 1_400_000_000  # GPS seconds of the flights' start (May 2024)

MissionFn = Callable[[float, float, float], list[ms.Row]]


def _standard(h0: float, V: float, scale: float) -> list[ms.Row]:
    return ms.standard_mission(h0, V, scale)


def _cruise(h0: float, V: float, scale: float) -> list[ms.Row]:
    return [ms.line(0.0, 0.0, 20000.0, 0.0, h0, V)]


def _short(h0: float, V: float, scale: float) -> list[ms.Row]:
    s = scale
    return [
        ms.line(0.0, 0.0, 400.0 * s, 0.0, h0, V),
        ms.orbit(400.0 * s, 200.0 * s, 200.0 * s, 1.0, h0 + 20.0, V),
        ms.line(
            400.0 * s,
            400.0 * s,
            -400.0 * s,
            400.0 * s,
            h0,
            V,
            exc=L.EXC_DOUBLETS,
            amp=0.12,
            period=9.0,
        ),  # fmt: skip
    ]


@dataclass(frozen=True)
class Scenario:
    """A named flight: platform, duration [s], outages, mission, wind, IMU model."""

    name: str
    platform: str
    duration_s: float
    outages: tuple[tuple[float, float], ...]
    description: str
    mission: MissionFn = _standard
    scale: float = 1.0
    wind: WindConfig = field(default_factory=WindConfig)
    imu: str = "stim318"
    heading0: float = 0.0


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "rtf14",
            "tp2",
            28 * 60.0,
            ((540.0, 300.0), (1080.0, 300.0)),
            "TP2, 28 min, 5-min GNSS outages after 9 and 18 min (paper RTF_STIM14)",
        ),
        Scenario(
            "rtf15",
            "tp2",
            16 * 60.0,
            ((360.0, 480.0),),
            "TP2, 16 min, 8-min GNSS outage after 6 min (paper RTF_STIM15)",
            wind=WindConfig(mean_n=(-3.0, 4.0, 0.0), turbulence="moderate"),
        ),
        Scenario(
            "off13",
            "tp2",
            23 * 60.0,
            ((720.0, 120.0),),
            "TP2, 23 min, 2-min GNSS outage after 12 min (paper OFF_STIM13)",
            wind=WindConfig(mean_n=(2.0, 2.0, 0.0)),
        ),
        Scenario(
            "delta",
            "concordes",
            20 * 60.0,
            ((600.0, 120.0),),
            "ConcordeS delta wing, 20 min, 2-min GNSS outage after 10 min",
            scale=0.5,
            wind=WindConfig(mean_n=(2.0, -1.5, 0.0), variation=1.0),
        ),
        Scenario(
            "long30",
            "tp2",
            30 * 60.0,
            ((900.0, 300.0),),
            "TP2, 30 min, benchmark flight with one 5-min outage",
        ),
        Scenario(
            "short",
            "tp2",
            90.0,
            ((45.0, 20.0),),
            "TP2, 90 s test flight: line, orbit with climb, doublets",
            mission=_short,
        ),
        Scenario(
            "short_delta",
            "concordes",
            90.0,
            ((45.0, 20.0),),
            "ConcordeS, 90 s test flight",
            mission=_short,
            scale=0.5,
        ),
        Scenario(
            "calm",
            "tp2",
            60.0,
            (),
            "TP2, 60 s straight cruise in still air (trim check)",
            mission=_cruise,
            wind=WindConfig((0.0, 0.0, 0.0), 0.0, 900.0, "none"),
        ),
        Scenario(
            "calm_delta",
            "concordes",
            60.0,
            (),
            "ConcordeS, 60 s straight cruise, still air",
            mission=_cruise,
            wind=WindConfig((0.0, 0.0, 0.0), 0.0, 900.0, "none"),
        ),
    )  # fmt: skip
}


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; the error lists the known names."""
    if name not in SCENARIOS:
        raise KeyError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def home_lla() -> tuple[float, float, float]:
    """Home [lat rad, lon rad, ground height m]."""
    return math.radians(HOME_LAT_DEG), math.radians(HOME_LON_DEG), GROUND_H
