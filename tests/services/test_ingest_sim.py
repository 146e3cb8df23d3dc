"""Ingest with the live simulator (``--sim``) as a subprocess on a real Zenoh router: streams at
their rates, an outage put withholds ``sensor/gnss`` but not ``reference/gnss``, SIGTERM exits 0.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
import zenoh
from svc_helpers import StampCollector, query_status, spawn_service, stop_service, wait_for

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
    col = StampCollector(session)
    seen, lock = col.seen, col.lock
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


# ---- benchmark: python tests/services/test_ingest_sim.py [--compute] [--speed X --duration S] --
def bench_compute(scenario: str, chunk_s: float) -> None:
    """Compute cost of the live simulator alone (no Zenoh): per chunk and x real time."""
    import time

    import numpy as np

    from vdm_estimator.sim.live import LiveSim
    from vdm_estimator.sim.runner import SimSettings

    t = time.perf_counter()
    sim = LiveSim(scenario, SimSettings(seed=0))
    setup = time.perf_counter() - t
    dts, n = [], 0
    while not sim.done:
        t = time.perf_counter()
        n += len(sim.advance(chunk_s))
        dts.append(time.perf_counter() - t)
    d = np.array(dts)
    print(f"{scenario} {sim.duration_s:.0f} s, chunks of {chunk_s} s: set-up {setup:.2f} s, "
          f"{len(d)} chunks, mean {1e3 * d.mean():.2f} ms p99 {1e3 * np.percentile(d, 99):.2f} "
          f"max {1e3 * d.max():.1f} ms; {d.sum():.1f} s -> {sim.duration_s / d.sum():.0f}x "
          f"real time ({sim.duration_s / (d.sum() + setup):.0f}x with set-up), "
          f"{n} messages")  # fmt: skip


def bench_service(scenario: str, speed: float, duration_s: float) -> None:
    """``ingest --sim`` as a subprocess at ``speed``: every IMU sample received, its lateness
    against the paced schedule, CPU and peak memory of the process, SIGTERM -> exit."""
    from svc_helpers import free_port

    from shared.zenoh_session import ZenohSettings

    ep = f"tcp/127.0.0.1:{free_port()}"
    router = zenoh.open(ZenohSettings(mode="router", listen=(ep,), connect=()).to_config())
    peer_cfg = ZenohSettings(mode="peer", listen=("tcp/127.0.0.1:0",), connect=(ep,))
    peer = zenoh.open(peer_cfg.to_config())
    try:
        _bench_run(peer, ep, scenario, speed, duration_s)
    finally:
        peer.close()
        router.close()


def _bench_run(
    peer: zenoh.Session, ep: str, scenario: str, speed: float, duration_s: float
) -> None:
    import os
    import time

    import numpy as np

    rec: list[tuple[float, int]] = []

    def on(s: zenoh.Sample) -> None:
        if str(s.key_expr).endswith("/" + keys.IMU):
            rec.append((time.monotonic(), decode(s.payload.to_bytes()).t_ns))

    _sub = peer.declare_subscriber(keys.key("**"), on)
    n_imu = round(duration_s * 100)
    args = ("--sim", scenario, "--speed", str(speed), "--duration", str(duration_s))
    proc = spawn_service("ingest", ep, *args, "--wait-subscribers", "20", "--linger", "5")
    try:
        while len(rec) < n_imu and proc.poll() is None:
            time.sleep(0.2)
        time.sleep(0.3)
        status = query_status(peer, "ingest")
        proc_dir = Path(f"/proc/{proc.pid}")
        stat = (proc_dir / "stat").read_text().split()
        cpu_s = (int(stat[13]) + int(stat[14])) / os.sysconf("SC_CLK_TCK")
        hwm = next(ln for ln in (proc_dir / "status").read_text().splitlines() if "VmHWM" in ln)
    finally:
        t = time.perf_counter()
        rc, _ = stop_service(proc)
        t_exit = time.perf_counter() - t
    w = np.array([r[0] for r in rec])
    ts = np.array([r[1] for r in rec], dtype=np.int64)
    flown_s = (ts[-1] - ts[0]) * 1e-9
    lag = (w - w[0]) - (ts - ts[0]) * 1e-9 / speed if speed > 0 else np.zeros(len(w))
    lag -= np.median(lag)
    print(f"{speed}x, {duration_s:.0f} s of {scenario}: IMU {len(rec)}/{n_imu} received, "
          f"stamp steps {sorted(set(np.diff(ts).tolist()))} ns; wall {w[-1] - w[0]:.2f} s "
          f"({flown_s / (w[-1] - w[0]):.1f}x real time); arrival vs schedule (median 0): "
          f"p1 {1e3 * np.percentile(lag, 1):.1f} p99 {1e3 * np.percentile(lag, 99):.1f} "
          f"max {1e3 * lag.max():.1f} ms; CPU {cpu_s:.1f} s ({100 * cpu_s / (w[-1] - w[0]):.0f}% "
          f"of a core, with start-up), peak RSS {int(hwm.split()[1]) / 1024:.0f} MB; "
          f"SIGTERM -> exit {1e3 * t_exit:.0f} ms (rc {rc})")  # fmt: skip
    if isinstance(status, Status):
        print("  status:", status.counters, {k: round(v, 2) for k, v in status.metrics.items()})


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--compute", action="store_true", help="the simulator alone, no Zenoh")
    p.add_argument("--scenario", default="long30")
    p.add_argument("--chunk", type=float, default=0.5)
    p.add_argument("--speed", type=float, default=8.0)
    p.add_argument("--duration", type=float, default=240.0)
    a = p.parse_args()
    if a.compute:
        bench_compute(a.scenario, a.chunk)
    else:
        bench_service(a.scenario, a.speed, a.duration)
