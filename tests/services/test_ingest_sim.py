"""Ingest with the live simulator (``--sim``) as a subprocess on a real Zenoh router: streams at
their rates, an outage put withholds ``sensor/gnss`` but not ``reference/gnss``, SIGTERM exits 0.
"""

from __future__ import annotations

import argparse
import threading
from collections import defaultdict

import pytest
import zenoh
from svc_helpers import query_status, spawn_service, stop_service, wait_for

from services.ingest.sim_source import settings_of
from services.outage import outage_command, send
from shared import keys
from shared.messages import Status, decode
from shared.service import ServiceConfig
from vdm_estimator.sim.output import t0_ns

MS = 10**6


def _steps(stamps: list[int]) -> set[int]:
    return {b - a for a, b in zip(stamps[:-1], stamps[1:], strict=True)}


def test_sim_source_streams_outage_and_sigterm(
    session: zenoh.Session, router_endpoint: str
) -> None:
    seen: dict[str, list[int]] = defaultdict(list)
    lock = threading.Lock()

    def on(sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes())
        with lock:
            seen[keys.suffix_of(str(sample.key_expr))].append(msg.t_ns)

    _sub = session.declare_subscriber(keys.key("**"), on)
    args = ("--sim", "short", "--seed", "2", "--speed", "5", "--duration", "20")
    proc = spawn_service("ingest", router_endpoint, *args, "--wait-subscribers", "20")
    try:
        assert wait_for(lambda: len(seen[keys.GNSS_POS]) >= 10, 40), proc.stderr
        send(session, outage_command(True, 3.0))  # 3 s of flight time
        assert wait_for(lambda: len(seen[keys.IMU]) >= 1200, 30)  # 12 s flown, outage over
        status = query_status(session, "ingest")
    finally:
        rc, err = stop_service(proc)
    assert rc == 0, err
    with lock:
        got = {k: sorted(v) for k, v in seen.items()}
    imu = got[keys.IMU]
    assert len(imu) < 2000  # stopped mid-flight by SIGTERM
    assert imu[0] == t0_ns() + 10 * MS and _steps(imu) == {10 * MS}  # 100 Hz, nothing lost
    assert _steps(got[keys.REFERENCE_TRUTH]) == {50 * MS}  # 20 Hz
    ref, nav = got[keys.REFERENCE_GNSS_POS], got[keys.GNSS_POS]
    assert _steps(ref) == {200 * MS}  # 5 Hz, kept coming through the outage
    assert len(got[keys.REFERENCE_GNSS_VEL]) == len(ref)
    withheld = sorted(set(ref) - set(nav))
    assert set(nav) <= set(ref) and 14 <= len(withheld) <= 16, withheld  # 3 s at 5 Hz
    assert withheld[-1] - withheld[0] <= 3000 * MS  # one window
    assert len(got[keys.CC]) > 40 * len(ref) / 5 * 0.9  # ~50 Hz commands
    assert len(got[keys.CC_RAW]) >= len(got[keys.CC]) - 5 and got[keys.TIME_SYNC]
    assert isinstance(status, Status)
    assert status.counters["chunks"] >= 20 and status.counters["outages"] == 1
    assert status.counters["gnss_withheld"] >= 2 * 14 and status.counters["rejected"] == 0
    assert 10.0 <= status.metrics["sim_time_s"] <= 20.0 and status.metrics["sim_x_realtime"] > 0


def test_sim_options_checked() -> None:
    def cfg(**kw: object) -> ServiceConfig:
        return ServiceConfig(name="ingest", args=argparse.Namespace(sim="short", **kw))

    name, st, chunk = settings_of(cfg(seed=4, duration=12.5, sim_chunk=0.25))
    assert (name, st.seed, st.duration_s, chunk) == ("short", 4, 12.5, 0.25)
    assert settings_of(cfg())[1].duration_s is None
    with pytest.raises(ValueError, match="--duration"):
        settings_of(cfg(duration=0.0))
    with pytest.raises(ValueError, match="--sim-chunk"):
        settings_of(cfg(sim_chunk=-1.0))
