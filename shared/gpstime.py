"""GPS time, the one time line of VDMNav (``docs/conventions.md``, Units and time).

GPS time counts from the GPS epoch, 1980-01-06 00:00:00 UTC, and runs ahead of UTC by the leap
seconds inserted since then: ``gps = utc - GPS_EPOCH_UNIX_S + LEAP_S`` (seconds on the UNIX line,
which counts UTC from 1970-01-01 without leap seconds). Every stamp ``t_ns`` (flight logs, the
simulator, the importers, live sensors, status stamps, the host clock) is integer ns on this
line; UNIX/UTC only appears at the edges (MAVLink ``time_unix_usec`` / ``time_usec``, ULog
``time_utc_usec``).

``LEAP_S`` is the GPS - UTC offset since 2017-01-01 (no leap second since): UTC stamps from
before 2017 would come out that many seconds off.

The conversions are plain integer arithmetic, so they take Python ints or numpy int64 arrays.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    import numpy as np

#: the GPS epoch (1980-01-06 00:00:00 UTC) on the UNIX time line [s]
GPS_EPOCH_UNIX_S = 315_964_800
#: GPS - UTC [s] (leap seconds since 1980; valid since 2017-01-01)
LEAP_S = 18
WEEK_S = 604_800
_NS = 1_000_000_000
#: GPS ns = UNIX ns + this
GPS_MINUS_UNIX_NS = (LEAP_S - GPS_EPOCH_UNIX_S) * _NS

T = TypeVar("T", int, "np.ndarray")


def unix_ns_to_gps_ns(unix_ns: T) -> T:
    """UNIX (UTC since 1970) time [ns] -> GPS time [ns]."""
    return unix_ns + GPS_MINUS_UNIX_NS


def gps_ns_to_unix_ns(gps_ns: T) -> T:
    """GPS time [ns] -> UNIX (UTC since 1970) time [ns]."""
    return gps_ns - GPS_MINUS_UNIX_NS


def unix_us_to_gps_ns(unix_us: T) -> T:
    """UNIX time [us] (MAVLink ``time_unix_usec``, ULog ``time_utc_usec``) -> GPS time [ns]."""
    return unix_us * 1000 + GPS_MINUS_UNIX_NS


def gps_ns_to_unix_us(gps_ns: T) -> T:
    """GPS time [ns] -> UNIX time [us] (MAVLink ``time_usec``), floored."""
    return (gps_ns - GPS_MINUS_UNIX_NS) // 1000


def gps_week_ms(gps_ns: int) -> tuple[int, int]:
    """(GPS week, milliseconds of the week) of a GPS time [ns] (floored to the ms)."""
    ms = gps_ns // 1_000_000
    return int(ms // (WEEK_S * 1000)), int(ms % (WEEK_S * 1000))


def week_ms_to_gps_ns(week: T, week_ms: T) -> T:
    """GPS week and milliseconds of the week -> GPS time [ns]."""
    return (week * (WEEK_S * 1000) + week_ms) * 1_000_000


def gps_now_ns() -> int:
    """The host clock (UTC) as GPS time [ns]."""
    return unix_ns_to_gps_ns(time.time_ns())
