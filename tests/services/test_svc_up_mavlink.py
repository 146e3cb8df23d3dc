"""``vdmnav up --mavlink``: the whole graph on a MAVLink link, the VDM solution fed back to the
autopilot as ``GPS_INPUT``.

A pymavlink peer posing as PX4 flies a simulated flight (``short``) over real UDP on loopback
into ``vdmnav up --mavlink udpin:... --gps-input always``: the messages ingest reads (HIGHRES_IMU,
GPS_RAW_INT, SERVO_OUTPUT_RAW from the commands, SYSTEM_TIME at 10 Hz), stamped in autopilot
time, at SPEED x real time. GiiNav aligns in the flight's first turn and hands over to the VDM
(30 s into the flight here: no airspeed), whose solutions then come back on the peer's socket.
Refusals of the options are checked on the parser, no service started."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")  # PX4 speaks MAVLink 2; pymavlink reads this at import
import numpy as np
import pytest
from pymavlink import mavutil  # noqa: E402
from svc_helpers import REPO, free_port

from services.ingest.px4 import DEFAULT_SERVO_MAP
from services.up import GraphOptions, commands, run
from shared import keys
from shared.earth import lla_to_ned
from shared.gpstime import gps_ns_to_unix_us
from shared.messages import ControlCommand, GnssPos, GnssVel, ImuSample, Message, Reference
from vdm_estimator.cli import build_parser
from vdm_estimator.sim.output import messages
from vdm_estimator.sim.runner import SimSettings, simulate

DURATION_S, SPEED, RATE_HZ = 46.0, 4.0, 4.0
BOOT0_US = 5_000_000  # the autopilot's time since boot at the flight's start
WEEK_NS = 7 * 86_400 * 10**9


class Px4Peer:
    """A pymavlink peer posing as PX4: sends a simulated flight's samples as the MAVLink
    messages ingest reads, stamped in autopilot time (``BOOT0_US`` at ``t0_ns``), and keeps the
    ``GPS_INPUT`` it receives (with their wall time of arrival)."""

    def __init__(self, port: int, t0_ns: int) -> None:
        self.conn: Any = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="common"
        )
        self.t0_ns = t0_ns
        self.fixes: dict[int, GnssPos] = {}  # GNSS positions waiting for their velocity
        self.gps_input: list[tuple[float, Any]] = []
        self.timesync_requests = 0

    def ap_us(self, t_ns: int) -> int:
        """Autopilot time [us] of a flight (GPS) time [ns]."""
        return BOOT0_US + (t_ns - self.t0_ns) // 1000

    def send(self, suffix: str, msg: Message) -> None:
        """One sample as PX4 sends it (GNSS: one GPS_RAW_INT once position and velocity are in)."""
        mav = self.conn.mav
        if isinstance(msg, ImuSample):
            t_us = self.ap_us(msg.t_ns)
            if (msg.t_ns - self.t0_ns) % 100_000_000 == 0:  # a clock pair at 10 Hz
                mav.system_time_send(gps_ns_to_unix_us(msg.t_ns), t_us // 1000)
            mav.highres_imu_send(t_us, *msg.f_b, *msg.omega_b, 0, 0, 0, 0, 0, 0, 0, 0b111111)
        elif isinstance(msg, GnssPos):
            self.fixes[msg.t_ns] = msg
        elif isinstance(msg, GnssVel) and (pos := self.fixes.pop(msg.t_ns, None)) is not None:
            self.send_fix(pos, msg)
        elif isinstance(msg, ControlCommand) and suffix == keys.CC:
            mav.servo_output_raw_send(self.ap_us(msg.t_ns) % 2**32, 0, *servo_pwm(msg.u))

    def send_fix(self, pos: GnssPos, vel: GnssVel) -> None:
        """GPS_RAW_INT of a fix (ellipsoidal height, ground speed and course, accuracies)."""
        lat, lon = (round(math.degrees(a) * 1e7) for a in pos.lla[:2])
        alt_mm = round(pos.lla[2] * 1000)
        vn, ve = vel.v_n[0], vel.v_n[1]
        cog = round(math.degrees(math.atan2(ve, vn)) * 100) % 36000
        self.conn.mav.gps_raw_int_send(
            self.ap_us(pos.t_ns), 3, lat, lon, alt_mm, 100, 100, round(math.hypot(vn, ve) * 100),
            cog, 12, alt_ellipsoid=alt_mm, h_acc=round(pos.sigma_ned[0] * 1000),
            v_acc=round(pos.sigma_ned[2] * 1000), vel_acc=round(vel.sigma_n[0] * 1000),
        )  # fmt: skip

    def receive(self) -> None:
        """Keep the waiting GPS_INPUT, count ingest's TIMESYNC requests."""
        while (m := self.conn.recv_match(blocking=False)) is not None:
            if m.get_type() == "GPS_INPUT":
                self.gps_input.append((time.monotonic(), m))
            elif m.get_type() == "TIMESYNC" and m.tc1 == 0:
                self.timesync_requests += 1

    def wait_for_ingest(self, timeout_s: float) -> bool:
        """Heartbeats until ingest, having heard one, sends its TIMESYNC request back: its
        socket is bound and it knows where the autopilot is."""
        end = time.monotonic() + timeout_s
        while self.timesync_requests == 0 and time.monotonic() < end:
            self.conn.mav.heartbeat_send(1, 3, 0, 0, 4)
            time.sleep(0.25)
            self.receive()
        return self.timesync_requests > 0

    def fly(self, items: list[tuple[str, int, Message]], speed: float) -> None:
        """Send the samples paced by their arrival time / ``speed``, receiving meanwhile."""
        wall0, log0 = time.monotonic(), items[0][1]
        for suffix, log_ns, msg in items:
            while (wait := wall0 + (log_ns - log0) * 1e-9 / speed - time.monotonic()) > 0.002:
                self.receive()
                time.sleep(min(wait, 0.005))
            self.send(suffix, msg)
        end = time.monotonic() + 1.0  # the last solutions' GPS_INPUT
        while time.monotonic() < end:
            self.receive()
            time.sleep(0.01)


def servo_pwm(u: tuple[float, ...]) -> list[int]:
    """SERVO_OUTPUT_RAW channels 1-8 [us] of a command, on ingest's default servo map (the
    inverse of its normalisation: throttle 1000 + 1000 u, surfaces 1500 + 500 u)."""
    pwm = [0] * 8
    for (ch, kind), v in zip(DEFAULT_SERVO_MAP, u, strict=True):
        pwm[ch - 1] = round(1000 + 1000 * v if kind == "throttle" else 1500 + 500 * v)
    return pwm


def gps_ns(m: Any) -> int:
    """The GPS time [ns] of a GPS_INPUT (week and ms of the week)."""
    return int(m.time_week) * WEEK_NS + int(m.time_week_ms) * 1_000_000


def horizontal_errors(got: list[Any], truth: list[Reference]) -> list[float]:
    """Horizontal distance [m] of each GPS_INPUT from the truth at its time (interpolated)."""
    t = np.array([r.t_ns for r in truth], dtype=float)
    lla = np.array([r.lla for r in truth])
    out = []
    for m in got:
        tm = float(gps_ns(m))
        ref = np.array([np.interp(tm, t, lla[:, k]) for k in range(3)])
        sol = np.array([math.radians(m.lat * 1e-7), math.radians(m.lon * 1e-7), m.alt])
        out.append(float(np.linalg.norm(lla_to_ned(sol, ref)[:2])))
    return out


def test_up_on_mavlink_feeds_the_vdm_solution_back(tmp_path: Path) -> None:
    items = messages(simulate("short", SimSettings(seed=3, duration_s=DURATION_S)))
    truth = [m for s, _, m in items if s == keys.REFERENCE_TRUTH and isinstance(m, Reference)]
    t0_ns = truth[0].t_ns
    port = free_port()  # (TCP; the UDP port of the same number is free in practice)
    peer = Px4Peer(port, t0_ns)
    log = open(tmp_path / "up.out", "wb")  # noqa: SIM115 (the process's output)
    cmd = [sys.executable, "-m", "vdm_estimator.cli", "up", "--mavlink", f"udpin:127.0.0.1:{port}",
           "--gps-input", "always", "--gps-input-rate", f"{RATE_HZ:g}", "--no-record",
           "-o", str(tmp_path), "--port", str(free_port())]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=log, stderr=subprocess.STDOUT)
    try:
        t_up = time.monotonic()
        assert peer.wait_for_ingest(90.0), (tmp_path / "up.out").read_text()[-2000:]
        t_fly = time.monotonic()
        peer.fly(items, SPEED)
        t_stop = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(30)
        print(f"up to ingest's link {t_fly - t_up:.1f} s, flight sent in {t_stop - t_fly:.1f} s, "
              f"stopped in {time.monotonic() - t_stop:.1f} s")  # fmt: skip
    finally:
        if proc.poll() is None:
            proc.kill()
        peer.conn.close()
        log.close()
    out = (tmp_path / "up.out").read_text()
    assert rc == 0 and "ingest=0" in out, out[-2000:]
    got = [m for _, m in peer.gps_input]
    assert len(got) >= 3, (len(got), (tmp_path / "ingest.log").read_text()[-2000:])
    arrival = [w for w, _ in peer.gps_input]
    assert len(got) <= RATE_HZ * (arrival[-1] - arrival[0]) + 2  # --gps-input-rate reached ingest
    t = [gps_ns(m) for m in got]
    assert all(t0_ns < a < b <= t0_ns + DURATION_S * 1e9 for a, b in zip(t, t[1:], strict=False))
    err = horizontal_errors(got, truth)
    fixes = [m.fix_type for m in got]
    print(f"{len(got)} GPS_INPUT from {(t[0] - t0_ns) * 1e-9:.1f} s of flight, fix types "
          f"{sorted(set(fixes))}, horizontal error median {np.median(err):.2f} m, "
          f"max {max(err):.2f} m")  # fmt: skip
    assert max(err) < 10.0, err
    assert all(f == 3 for f in fixes), fixes  # the healthy VDM's solution: a 3D fix


BAD = [  # (arguments after FLIGHT-less ``up``, what the message names)
    (["--mavlink", "udpin:127.0.0.1:14550", "--exit-after-replay"], "--exit-after-replay"),
    (["--mavlink", "udpin:127.0.0.1:14550", "--sim", "short"], "--sim and --mavlink"),
    (["f.mcap", "--mavlink", "udpin:127.0.0.1:14550"], "FLIGHT and --mavlink"),
    (["f.mcap", "--gps-input", "always"], "--gps-input needs the MAVLink source"),
    (["--sim", "short", "--gps-input-rate", "2"], "--gps-input-rate needs the MAVLink source"),
    (["--mavlink", "udpin:127.0.0.1:14550", "--gps-input-rate", "2"], "needs --gps-input"),
    (["--mavlink", "udp:x", "--gps-input", "always", "--gps-input-rate", "0"], "must be > 0"),
    (["--mavlink", "udpin:127.0.0.1:14550", "--cc", "log"], "--cc log"),
]


@pytest.mark.parametrize(("argv", "named"), BAD)
def test_up_refuses_mavlink_misuse(
    argv: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_dir = tmp_path / "up"
    args = build_parser().parse_args(["up", *argv, "-o", str(out_dir)])
    assert run(args) == 2
    assert named in capsys.readouterr().err
    assert not out_dir.exists()  # refused before anything started


def test_up_mavlink_options_reach_ingest(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["up", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    for opt in ("--mavlink ENDPOINT", "--gps-input {coasting,always}", "--gps-input-rate HZ"):
        assert opt in help_text
    o = GraphOptions(None, Path("up_out"), mavlink="udpin:0.0.0.0:14550", gps_input="coasting",
                     gps_input_rate=2.0, tls=False)  # fmt: skip
    name, argv = commands(o)[-1]
    assert name == "ingest" and "--replay" not in argv and "--sim" not in argv
    i = argv.index("--mavlink")
    assert argv[i : i + 5] == ["--mavlink", "udpin:0.0.0.0:14550", "--gps-input", "coasting",
                               "--gps-input-rate"] and argv[i + 5] == "2"  # fmt: skip
