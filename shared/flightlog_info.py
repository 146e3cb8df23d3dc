"""Flight description stored in every flight log (MCAP metadata record ``vdmnav.flight``).

All values of an MCAP metadata record are strings; the encoding of each field is documented in
``docs/log-format.md`` (section "Flight metadata") and implemented by :func:`info_to_metadata` /
:func:`info_from_metadata`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

METADATA_NAME = "vdmnav.flight"
FORMAT_NAME = "vdmnav-flight"
FORMAT_VERSION = 1


class FlightLogError(Exception):
    """A flight log that cannot be read or written; the text names the file and the problem."""


@dataclass(frozen=True)
class FlightInfo:
    """What a flight is: scenario, platform config, GPS start time, duration, GNSS outages.

    ``outages`` are (start [s after t0], duration [s]) pairs, sorted or not, as the scenario
    defines them; ``seed`` is the simulator seed (None for real flights); ``extra`` holds free
    string key/values (e.g. the importer's source file)."""

    scenario: str
    platform: str
    t0_ns: int
    duration_s: float
    outages: tuple[tuple[float, float], ...]
    seed: int | None = None
    extra: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.t0_ns, int) or isinstance(self.t0_ns, bool) or self.t0_ns < 0:
            raise ValueError(f"FlightInfo.t0_ns must be a non-negative int, got {self.t0_ns!r}")
        if not math.isfinite(self.duration_s) or self.duration_s < 0:
            raise ValueError(f"FlightInfo.duration_s must be >= 0, got {self.duration_s!r}")
        outages = tuple((float(s), float(d)) for s, d in self.outages)
        for i, (s, d) in enumerate(outages):
            if not (math.isfinite(s) and math.isfinite(d) and s >= 0 and d > 0):
                raise ValueError(f"FlightInfo.outages[{i}] = {(s, d)}: need start >= 0, dur > 0")
        object.__setattr__(self, "outages", outages)
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in self.extra.items()):
            raise ValueError("FlightInfo.extra must map str to str")


def info_to_metadata(info: FlightInfo, vehicle: str) -> dict[str, str]:
    """The string map of the ``vdmnav.flight`` metadata record."""
    return {
        "format": FORMAT_NAME,
        "format_version": str(FORMAT_VERSION),
        "scenario": info.scenario,
        "platform": info.platform,
        "vehicle": vehicle,
        "t0_ns": str(info.t0_ns),
        "duration_s": repr(float(info.duration_s)),
        "outages": json.dumps([list(o) for o in info.outages]),
        "seed": "" if info.seed is None else str(info.seed),
        "extra": json.dumps(info.extra, sort_keys=True),
    }


def info_from_metadata(meta: dict[str, str], where: str) -> tuple[FlightInfo, str]:
    """Parse the ``vdmnav.flight`` record into (FlightInfo, vehicle).

    Raises :class:`FlightLogError` naming ``where`` and the bad key."""

    def get(k: str) -> str:
        if k not in meta:
            raise FlightLogError(f"{where}: flight metadata lacks key {k!r}")
        return meta[k]

    try:
        version = int(get("format_version"))
    except ValueError as exc:
        raise FlightLogError(f"{where}: bad flight metadata format_version") from exc
    if version > FORMAT_VERSION:
        raise FlightLogError(
            f"{where}: flight log format version {version} is newer than this reader's "
            f"({FORMAT_VERSION})"
        )
    key = ""
    try:
        key = "outages"
        outages = tuple((float(s), float(d)) for s, d in json.loads(get(key)))
        key = "extra"
        extra = json.loads(get(key))
        key = "t0_ns"
        t0 = int(get(key))
        key = "duration_s"
        duration = float(get(key))
        key = "seed"
        seed = int(get(key)) if get(key) else None
        info = FlightInfo(get("scenario"), get("platform"), t0, duration, outages, seed, extra)
    except FlightLogError:
        raise
    except (ValueError, TypeError) as exc:
        raise FlightLogError(f"{where}: bad flight metadata {key!r}: {exc}") from exc
    return info, meta.get("vehicle", "")
