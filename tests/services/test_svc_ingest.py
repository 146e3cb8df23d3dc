"""Ingest: routing, outage gate, and a paced replay with an outage injected by a Zenoh put."""

from __future__ import annotations

import threading

import pytest
import zenoh
from svc_helpers import StampCollector, wait_for
from synth import T0, flight

from services.ingest.gate import OutageGate, route
from services.ingest.service import Ingest, replay
from services.outage import outage_command, send
from shared import keys
from shared.messages import GnssOutageCommand
from shared.service import ServiceConfig
from shared.zenoh_session import ZenohSettings

S = 10**9


def test_gate_duration_counts_flight_time() -> None:
    g = OutageGate()
    assert route(keys.GNSS_POS, T0, g) == (keys.REFERENCE_GNSS_POS, keys.GNSS_POS)
    g.command(GnssOutageCommand(0, "t", True, 2.0))
    assert route(keys.GNSS_VEL, T0 + S, g) == (keys.REFERENCE_GNSS_VEL,)
    assert route(keys.IMU, T0 + S, g) == (keys.IMU,)
    assert g.withhold(T0 + 2 * S - 1)
    assert not g.withhold(T0 + 2 * S)  # expired at start + duration
    g.command(GnssOutageCommand(0, "t", True, 0.0))  # until cleared
    assert g.withhold(T0 + 1000 * S)
    g.command(GnssOutageCommand(0, "t", False, 0.0))
    assert not g.withhold(T0 + 1000 * S)
    with pytest.raises(ValueError, match="duration_s"):
        g.command(GnssOutageCommand(0, "t", True, -1.0))


def test_gate_scheduled_start_is_flight_time() -> None:
    g = OutageGate()
    route(keys.IMU, T0, g)
    g.command(GnssOutageCommand(0, "t", True, 3.0, start_t_ns=T0 + 10 * S))
    assert not g.withhold(T0 + 10 * S - 1) and not g.withholding  # before its start: GNSS flows
    assert g.withhold(T0 + 10 * S) and g.withholding
    assert g.withhold(T0 + 13 * S - 1) and not g.withhold(T0 + 13 * S)  # start + duration
    g.command(GnssOutageCommand(0, "t", True, 1.0, start_t_ns=T0))  # already past: from now
    assert g.withhold(T0 + 13 * S + 1) and not g.withhold(T0 + 14 * S)
    with pytest.raises(ValueError, match="start_t_ns"):
        g.command(GnssOutageCommand(0, "t", True, 1.0, start_t_ns=-1))


def test_replay_with_outage_put(session: zenoh.Session, client_settings: ZenohSettings) -> None:
    col = StampCollector(session)  # kept: its subscriber lives as long as it does
    seen = col.seen
    config = ServiceConfig(name="ingest", zenoh=client_settings)
    svc_session = zenoh.open(client_settings.to_config())
    with svc_session, Ingest(svc_session, config) as svc:
        assert svc.wait_for_subscribers(10)
        t = threading.Thread(target=replay, args=(svc, flight(3.0), 2.0))
        t.start()
        assert wait_for(lambda: len(seen[keys.GNSS_POS]) >= 8, 10)
        send(session, outage_command(True, 0.5))
        t.join(20)
        assert not t.is_alive()
        counters = dict(svc.counters)
    ref = seen[keys.REFERENCE_GNSS_POS]
    nav = seen[keys.GNSS_POS]
    assert len(ref) == 30 and len(seen[keys.IMU]) == 300 and len(seen[keys.REFERENCE_TRUTH]) == 30
    withheld = sorted(set(ref) - set(nav))
    # 0.5 s of flight time at 10 Hz: 5 samples (6 if the command lands between two samples' stamps)
    assert 4 <= len(withheld) <= 6, withheld
    assert withheld[-1] - withheld[0] <= 0.55 * S  # one contiguous window
    assert counters["gnss_withheld"] == 2 * len(withheld) and counters["outages"] == 1
    assert counters["published"] == 390
