"""The recorder never loses what it was given: a full disk (real ENOSPC: the file is a symlink
to ``/dev/full``) or a missing directory costs only the samples that could not be written
(counted, one log line, no traceback) and recording resumes in a new part; a recorder killed
with SIGKILL loses at most its last flush period, and ``vdmnav log repair`` makes the file one
the ``mcap`` library's seeking reader opens."""

from __future__ import annotations

import logging
import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh
from mcap.reader import make_reader
from svc_helpers import REPO, query_status, spawn_service, wait_for

from services.recorder.service import ROTATE_MIN, rotate_seconds
from services.recorder.sink import RotatingSink, part_path
from shared import keys
from shared.flightlog import FlightInfo, FlightLogError, FlightLogWriter, read_flight
from shared.flightlog_repair import repair
from shared.messages import ImuSample, encode

T0 = 1_400_000_000_000_000_000
INFO = FlightInfo("recorded", "tp2", T0, 0.0, ())


def imu(i: int) -> bytes:
    return encode(ImuSample(T0 + i * 10_000_000, "t", (0.0, 0.0, -9.81), (0.0, 0.0, 0.0), 0.01))


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def put(sink: RotatingSink, clock: Clock, first: int, n: int) -> None:
    for i in range(first, first + n):
        clock.t += 0.01  # 100 Hz
        sink.write(keys.IMU, "imu", imu(i), T0 + i * 10_000_000, T0 + i * 10_000_000)


def seeking_count(path: Path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_full_disk_is_counted_logged_once_and_recording_resumes_in_a_new_part(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "rec.mcap"
    path.symlink_to("/dev/full")  # every write to it fails with ENOSPC
    clock = Clock()
    with caplog.at_level(logging.INFO, logger="services.recorder.sink"):
        sink = RotatingSink(path, lambda: INFO, "uav1", flush_s=0.5, retry_s=2.0, clock=clock)
        put(sink, clock, 0, 300)  # 3 s: the first flush fails, 2 s later part 1 opens
        sink.close()
    assert sink.failures == 1 and sink.files == [path, part_path(path, 1)]
    assert sink.written + sink.unwritten == 300
    assert 50 <= sink.unwritten <= 260, sink.unwritten  # 0.5 s to the flush + 2 s to the retry
    errors = [r for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) == 1 and errors[0].exc_info is None
    assert "No space left on device" in errors[0].getMessage()
    assert "rec.1.mcap" in caplog.text  # "recording into ..."
    log = read_flight(part_path(path, 1))
    assert log.count(keys.IMU) == sink.written == seeking_count(part_path(path, 1))


def test_missing_directory_at_start_then_created(tmp_path: Path) -> None:
    path = tmp_path / "later" / "rec.mcap"
    clock = Clock()
    sink = RotatingSink(path, lambda: INFO, "uav1", retry_s=1.0, clock=clock)
    assert sink.writer is None and sink.failures == 1
    put(sink, clock, 0, 150)  # retried at 1 s: still missing
    assert sink.written == 0 and sink.unwritten == 150 and sink.failures == 2
    path.parent.mkdir()
    put(sink, clock, 150, 150)
    sink.close()
    assert sink.files == [part_path(path, 2)]
    assert 0 < sink.written < 150 and sink.written + sink.unwritten == 300
    assert read_flight(part_path(path, 2)).count(keys.IMU) == sink.written


def test_rotation_every_period(tmp_path: Path) -> None:
    path = tmp_path / "rec.mcap"
    clock = Clock()
    sink = RotatingSink(path, lambda: INFO, "uav1", rotate_s=1.0, clock=clock)
    put(sink, clock, 0, 350)
    sink.close()
    assert sink.files == [part_path(path, n) for n in range(4)] and sink.unwritten == 0
    assert sum(read_flight(p).count(keys.IMU) for p in sink.files) == 350


def test_rotation_is_on_by_default_and_0_turns_it_off() -> None:
    # the summary's chunk index grows with the file: a part per hour bounds it
    assert ROTATE_MIN == 60.0 and rotate_seconds(ROTATE_MIN) == 3600.0
    assert rotate_seconds(0) is None and rotate_seconds(None) is None
    assert rotate_seconds(0.5) == 30.0
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="rotate_min must be >= 0"):
            rotate_seconds(bad)


def test_killed_recorder_loses_at_most_a_flush_and_repairs(
    router_endpoint: str, session: zenoh.Session, tmp_path: Path
) -> None:
    out = tmp_path / "rec.mcap"
    proc = spawn_service("recorder", router_endpoint, "-o", str(out), "--flush-s", "0.5")
    try:
        assert wait_for(lambda: query_status(session, "recorder") is not None, 30)
        block = zenoh.CongestionControl.BLOCK
        pub = session.declare_publisher(keys.key(keys.IMU), congestion_control=block)
        n = 200
        for i in range(n):
            pub.put(imu(i))

        def written() -> int:
            st = query_status(session, "recorder")
            return -1 if st is None else int(st.counters.get("written", -1))  # type: ignore[attr-defined]

        assert wait_for(lambda: written() >= n, 10)
        time.sleep(1.2)  # more than a flush period with nothing new: all of it is flushed
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    with pytest.raises(Exception):  # noqa: B017 (any error: the seeking reader needs the summary)
        seeking_count(out)
    fixed = tmp_path / "fixed.mcap"
    cp = subprocess.run([sys.executable, "-m", "vdm_estimator.cli", "log", "repair", str(out),
                         "-o", str(fixed)], cwd=REPO, capture_output=True, text=True, timeout=60,
                        env=dict(os.environ, PYTHONPATH=str(REPO)))  # fmt: skip
    assert cp.returncode == 0, cp.stderr
    assert "from the unfinished" in cp.stdout
    with open(fixed, "rb") as f:
        topics = [ch.topic for _, ch, _ in make_reader(f).iter_messages()]
    assert topics.count(keys.key(keys.IMU)) == n  # nothing lost
    assert read_flight(fixed).count(keys.IMU) == n and read_flight(fixed).complete


def test_repair_refuses_a_non_log_and_its_own_path(tmp_path: Path) -> None:
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"hello")
    with pytest.raises(FlightLogError, match="no MCAP magic"):
        repair(bad, tmp_path / "y.mcap")
    with pytest.raises(FlightLogError, match="another output path"):
        repair(bad, bad)


def _first_chunk(buf: bytes) -> tuple[int, int]:
    """(body offset, length) of the first chunk record of an MCAP file."""
    pos = len(b"\x89MCAP0\r\n")
    while True:
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        if opcode == 0x06:
            return pos + 9, length
        pos += 9 + length


def test_a_damaged_first_chunk_costs_only_its_own_messages(tmp_path: Path) -> None:
    """Channels are declared again after the chunk that first carried them."""
    path = tmp_path / "rec.mcap"
    with FlightLogWriter(path, INFO) as w:
        for i in range(100):
            w.write_payload(keys.IMU, "imu", imu(i), T0 + i, T0 + i)
        w.flush()
        for i in range(100, 250):
            w.write_payload(keys.IMU, "imu", imu(i), T0 + i, T0 + i)
    assert seeking_count(path) == 250  # the repeated records are valid MCAP
    buf = bytearray(path.read_bytes())
    body, length = _first_chunk(bytes(buf))
    for k in range(body + length // 2, body + length // 2 + 16):
        buf[k] ^= 0xFF
    path.write_bytes(bytes(buf))
    log = read_flight(path)
    assert log.count(keys.IMU) == 150
    assert any("chunk" in e for e in log.errors), log.errors
