"""GPS_INPUT: the VDM solution back to the autopilot (ingest ``--gps-input``), received by a
pymavlink peer posing as PX4 over real UDP on loopback."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from datetime import UTC, datetime, timedelta
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
import pytest
import zenoh
from pymavlink import mavutil  # noqa: E402
from svc_helpers import free_port, query_status, spawn_service, stop_service, wait_for
from synth import nav

from services.ingest.gps_input import NO_FIX, GpsInputFeed, gps_input_fields
from shared import geoid, keys
from shared.messages import encode
from vdm_estimator.core.health import OVERLOAD
from vdm_estimator.sim.scenarios import T0_GPS_S

GPS_EPOCH = datetime(1980, 1, 6, tzinfo=UTC)
LEAP = timedelta(seconds=18)
#: 2026-12-17 12:00:00 UTC as GPS time [ns]: since 1980-01-06, + 18 leap seconds
NOON = datetime(2026, 12, 17, 12, 0, 0, tzinfo=UTC)
SINCE = NOON + LEAP - GPS_EPOCH
T_NS = (SINCE.days * 86_400 + SINCE.seconds) * 1_000_000_000
#: its GPS week (2449, 2026-12-13..19) and ms of the week (Thursday noon + 18 s), by the calendar
WEEK, WEEK_MS = SINCE.days // 7, ((SINCE.days % 7) * 86_400 + SINCE.seconds) * 1000


def test_gps_week_from_the_calendar() -> None:
    assert (WEEK, WEEK_MS) == (2449, (4 * 86_400 + 12 * 3600 + 18) * 1000)
    f = gps_input_fields(nav(T_NS, [0.0, 0.0, -50.0], "vdm"))
    assert (f["time_week"], f["time_week_ms"]) == (WEEK, WEEK_MS)
    assert f["time_usec"] == int(NOON.timestamp()) * 1_000_000


def test_fields_of_a_simulated_flight() -> None:
    """A replayed simulated flight (1980-based GPS time, T0_GPS_S): its week, ms and UTC."""
    t0 = GPS_EPOCH + timedelta(seconds=T0_GPS_S)  # the GPS clock's reading as a date
    f = gps_input_fields(nav(T0_GPS_S * 1_000_000_000 + 250_000_000, [0.0, 0.0, -50.0], "vdm"))
    sunday = datetime(2024, 5, 12, tzinfo=UTC)  # GPS week 2314 began on Sunday 2024-05-12
    assert t0.date() == datetime(2024, 5, 17).date()
    assert f["time_week"] == (sunday - GPS_EPOCH).days // 7 == 2314
    assert f["time_week_ms"] == round((t0 - sunday).total_seconds() * 1000) + 250
    assert f["time_usec"] == round((t0 - LEAP).timestamp() * 1_000_000) + 250_000


def test_fields_and_health() -> None:
    sol = dataclasses.replace(nav(T_NS, [100.0, -50.0, -80.0], "vdm"), v_n=(20.0, -3.0, 0.5))
    f = gps_input_fields(sol)
    assert f["fix_type"] == 3 and f["time_usec"] == int(NOON.timestamp()) * 1_000_000
    n = geoid.undulation(sol.lla[0], sol.lla[1]) or 0.0  # GPS_INPUT's alt is AMSL
    assert f["lat"] == round(math.degrees(sol.lla[0]) * 1e7)
    assert f["alt"] == pytest.approx(sol.lla[2] - n, abs=1e-9)
    assert (f["vn"], f["ve"], f["vd"]) == (20.0, -3.0, 0.5)
    assert f["horiz_accuracy"] == pytest.approx(math.hypot(2.0, 2.0)) and f["vert_accuracy"] == 3.0
    assert gps_input_fields(dataclasses.replace(sol, health=4))["fix_type"] == NO_FIX
    # an epoch run with load shedding is a valid solution; with another bit it is not
    assert gps_input_fields(dataclasses.replace(sol, health=OVERLOAD))["fix_type"] == 3
    assert gps_input_fields(dataclasses.replace(sol, health=OVERLOAD | 4))["fix_type"] == NO_FIX


def _pair() -> tuple[mavutil.mavfile, mavutil.mavfile]:
    port = free_port()
    listener = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    sender = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=42)
    return listener, sender


def test_feed_sends_while_coasting_at_its_rate() -> None:
    listener, sender = _pair()
    now = [0.0]
    feed = GpsInputFeed(sender, "coasting", rate_hz=5.0, clock=lambda: now[0])
    try:
        sol = nav(T_NS, [10.0, 20.0, -100.0], "vdm")
        assert not feed.on_solution(sol)  # aided: the autopilot has its own receiver
        coasting = dataclasses.replace(sol, coasting=True)
        assert feed.on_solution(coasting)
        now[0] = 0.1
        assert not feed.on_solution(coasting)  # 5 Hz at most
        now[0] = 0.21
        assert feed.on_solution(coasting)
        got = [listener.recv_match(type="GPS_INPUT", blocking=True, timeout=5) for _ in range(2)]
        assert all(m is not None for m in got) and feed.sent == 2
        m = got[0]
        assert m.lat == round(math.degrees(sol.lla[0]) * 1e7) and m.fix_type == 3
        assert (m.time_week, m.time_week_ms) == (WEEK, WEEK_MS) and m.satellites_visible > 0
        assert m.time_usec == int(NOON.timestamp()) * 1_000_000
        with pytest.raises(ValueError, match="when"):
            GpsInputFeed(sender, "sometimes")
    finally:
        listener.close()
        sender.close()


def test_ingest_sends_the_vdm_solution_to_the_autopilot(
    session: zenoh.Session, router_endpoint: str
) -> None:
    port = free_port()
    proc = spawn_service(
        "ingest", router_endpoint, "--mavlink", f"udpin:127.0.0.1:{port}", "--gps-input", "always"
    )
    px4 = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1)
    pub = session.declare_publisher(keys.key(keys.NAV_VDM))
    try:
        got: list[Any] = []

        def exchange() -> bool:
            px4.mav.heartbeat_send(1, 3, 0, 0, 4)  # PX4 speaks first: ingest learns where it is
            pub.put(encode(nav(T_NS, [5.0, 5.0, -60.0], "vdm")))
            m = px4.recv_match(type="GPS_INPUT", blocking=True, timeout=0.3)
            if m is not None:
                got.append(m)
            return bool(got)

        assert wait_for(exchange, 20.0), "no GPS_INPUT from ingest"
        assert got[0].fix_type == 3 and (got[0].time_week, got[0].time_week_ms) == (WEEK, WEEK_MS)

        def counted() -> bool:  # the status is refreshed once a second
            st: Any = query_status(session, "ingest")
            return st is not None and st.counters.get("gps_input_sent", 0) >= 1

        assert wait_for(counted, 5.0)
    finally:
        px4.close()
        stop_service(proc)
    time.sleep(0.1)
