"""GPS time (``shared.gpstime``): the 1980-01-06 epoch, 18 leap seconds, week / ms of week.

Expected values come from calendar arithmetic (``datetime``) or published GPS week numbers,
never from the code under test."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import numpy as np

from shared import gpstime, service
from shared.stamp_guard import StampGuard
from vdm_estimator.sim.scenarios import T0_GPS_S

S = 1_000_000_000
GPS_EPOCH = datetime(1980, 1, 6, tzinfo=UTC)
LEAP = timedelta(seconds=18)


def unix_ns(t: datetime) -> int:
    d = t - datetime(1970, 1, 1, tzinfo=UTC)
    return (d.days * 86_400 + d.seconds) * S + d.microseconds * 1000


def gps_ns(utc: datetime) -> int:
    """GPS time [ns] of a UTC instant by the calendar: since 1980-01-06, plus the leap seconds."""
    d = utc + LEAP - GPS_EPOCH
    return (d.days * 86_400 + d.seconds) * S + d.microseconds * 1000


def test_constants_match_the_calendar() -> None:
    assert unix_ns(GPS_EPOCH) == gpstime.GPS_EPOCH_UNIX_S * S
    assert gpstime.LEAP_S == 18 and gpstime.WEEK_S == 7 * 86_400


def test_week_and_ms_of_a_known_date() -> None:
    utc = datetime(2026, 12, 17, tzinfo=UTC)  # a Thursday of GPS week 2449 (2026-12-13..19)
    t = gpstime.unix_ns_to_gps_ns(unix_ns(utc))
    assert t == gps_ns(utc)
    since = utc + LEAP - GPS_EPOCH
    assert gpstime.gps_week_ms(t) == (since.days // 7, ((since.days % 7) * 86_400 + 18) * 1000)
    assert gpstime.gps_week_ms(t) == (2449, 4 * 86_400_000 + 18_000)
    # published: week 2000 began 2018-05-06 and the 2nd rollover, week 2048, on 2019-04-07 (GPS)
    assert gpstime.gps_week_ms(gps_ns(datetime(2018, 5, 6, tzinfo=UTC) - LEAP)) == (2000, 0)
    w2048 = gpstime.unix_ns_to_gps_ns(unix_ns(datetime(2019, 4, 6, 23, 59, 42, tzinfo=UTC)))
    assert gpstime.gps_week_ms(w2048) == (2048, 0)
    assert gpstime.gps_week_ms(w2048 - 1) == (2047, 7 * 86_400_000 - 1)  # floored to the ms


def test_conversions_invert_each_other() -> None:
    utc = datetime(2024, 2, 29, 13, 14, 15, 123_456, tzinfo=UTC)
    u_ns = unix_ns(utc)
    g = gpstime.unix_ns_to_gps_ns(u_ns)
    assert g == gps_ns(utc) and gpstime.gps_ns_to_unix_ns(g) == u_ns
    assert gpstime.unix_us_to_gps_ns(u_ns // 1000) == g
    assert gpstime.gps_ns_to_unix_us(g) == u_ns // 1000
    week, ms = gpstime.gps_week_ms(g)
    assert gpstime.week_ms_to_gps_ns(week, ms) == g // 1_000_000 * 1_000_000
    # the importers convert whole int64 columns
    us = np.array([u_ns // 1000, u_ns // 1000 + 1], np.int64)
    assert gpstime.unix_us_to_gps_ns(us).tolist() == [g, g + 1000]
    assert gpstime.gps_ns_to_unix_us(gpstime.unix_us_to_gps_ns(us)).tolist() == us.tolist()


def test_host_clock_is_gps_time_from_1980() -> None:
    assert service.gps_now_ns is gpstime.gps_now_ns  # the status / command stamps
    before = gps_ns(datetime.now(UTC))
    now = gpstime.gps_now_ns()
    after = gps_ns(datetime.now(UTC))
    assert before - S < now < after + S


def test_host_clock_check_on_the_one_line() -> None:
    """Live mode's "stamp ahead of the host clock" check: a simulated flight (1.4e9 GPS s, May
    2024) and a stamp of now pass; a stamp on the old UNIX + 18 s line (~10 years ahead of the
    1980 line) is in the future."""
    assert datetime(2024, 5, 1, tzinfo=UTC) < GPS_EPOCH + timedelta(seconds=T0_GPS_S) - LEAP
    g = StampGuard(max_ahead_s=2.0, confirm=1, host_ahead_s=1.0, now_ns=gpstime.gps_now_ns)
    assert g.check(T0_GPS_S * S) is None
    assert g.check(gps_ns(datetime.now(UTC))) is None
    old_line = unix_ns(datetime.now(UTC)) + 18 * S
    assert g.check(old_line) is not None
