"""A short flight replayed through ingest into the recorder, with an outage from the CLI.

All three are subprocesses on a real Zenoh router on loopback; every one exits 0."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import zenoh
from svc_helpers import REPO, spawn_service, stop_service, wait_for
from synth import flight

from shared import keys
from shared.flightlog import FlightInfo, FlightLogWriter, read_flight
from shared.messages import CommandAck, GnssOutageCommand

DURATION_S = 10.0


def write_flight(path: Path) -> None:
    """A 10 s synthetic flight log (IMU 100 Hz, GNSS and reference 10 Hz)."""
    info = FlightInfo("synthetic", "tp2", 0, DURATION_S, ())
    with FlightLogWriter(path, info) as w:
        for suffix, t, msg in flight(DURATION_S):
            w.write(suffix, msg, t)


def test_replay_outage_record(session: zenoh.Session, router_endpoint: str, tmp_path: Path) -> None:
    src, out = tmp_path / "in.mcap", tmp_path / "rec.mcap"
    write_flight(src)
    rec = spawn_service("recorder", router_endpoint, "-o", str(out))
    ingest = None
    try:
        seen: list[int] = []
        _sub = session.declare_subscriber(keys.key(keys.GNSS_POS), lambda s: seen.append(1))
        ingest = spawn_service(
            "ingest",
            router_endpoint,
            "--replay",
            str(src),
            "--speed",
            "2",
            "--wait-subscribers",
            "20",
        )
        assert wait_for(lambda: len(seen) >= 5, 30)
        env = dict(os.environ, PYTHONPATH=str(REPO))
        cli = subprocess.run(
            [
                sys.executable,
                "-m",
                "services.outage",
                "--connect",
                router_endpoint,
                "--settle",
                "0.5",
                "start",
                "--duration",
                "2",
            ],
            cwd=REPO,
            env=env,
            capture_output=True,
            timeout=30,
        )
        assert cli.returncode == 0, cli.stderr
        assert ingest.wait(60) == 0, ingest.stderr.read() if ingest.stderr else ""
        wait_for(lambda: False, 0.5)  # let the recorder drain
    finally:
        rc, err = stop_service(rec)
        if ingest is not None and ingest.poll() is None:
            stop_service(ingest)
    assert rc == 0, err
    log = read_flight(out)
    assert log.count(keys.IMU) == 1000
    assert log.count(keys.REFERENCE_GNSS_POS) == 100 and log.count(keys.REFERENCE_TRUTH) == 100
    withheld = log.count(keys.REFERENCE_GNSS_POS) - log.count(keys.GNSS_POS)
    assert 19 <= withheld <= 21  # 2 s of flight time at 10 Hz
    assert log.count(keys.GNSS_VEL) == log.count(keys.GNSS_POS)
    cmds = log.stream(keys.CMD_GNSS_OUTAGE)
    assert len(cmds) == 1 and isinstance(cmds[0], GnssOutageCommand) and cmds[0].active
    # the command's answer is in the log too: who commanded, and that ingest obeyed
    acks = log.stream("ack/ingest")
    assert len(acks) == 1 and isinstance(acks[0], CommandAck) and acks[0].accepted, acks
    assert (acks[0].command, acks[0].command_source) == (keys.CMD_GNSS_OUTAGE, cmds[0].source)
    assert acks[0].command_t_ns == cmds[0].t_ns
    assert log.count(keys.status_key("ingest").split("/", 2)[2]) >= 2
