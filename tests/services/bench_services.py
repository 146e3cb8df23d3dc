"""Service-graph benchmarks (not collected by pytest): ``python tests/services/bench_services.py``.

1. latency: ControlCommandRaw put at 100 Hz -> ControlCommand received back through the router
   and the time-sync service (decode, model, encode, publish): median / p99;
2. fastest replay: ingest ``--speed 0`` of a 120 s synthetic flight to a counting subscriber:
   samples/s, multiple of real time, samples lost;
3. SIGTERM -> exit time of a service process;
4. time-sync re-tagging error on synthetic clocks.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import numpy as np
import zenoh

sys.path.insert(0, str(Path(__file__).parent))
from svc_helpers import (  # noqa: E402
    free_port,
    matching,
    spawn_service,
    stop_service,
    wait_for,
)
from synth import flight  # noqa: E402
from test_svc_time_sync import pairs, true_gps  # noqa: E402

from services.time_sync.rls import NS, ClockModel  # noqa: E402
from shared import keys  # noqa: E402
from shared.flightlog import FlightInfo, FlightLogWriter  # noqa: E402
from shared.messages import ControlCommandRaw, TimeSync, encode  # noqa: E402
from shared.zenoh_session import ZenohSettings  # noqa: E402


def latency(session: zenoh.Session, ep: str) -> None:
    proc = spawn_service("time_sync", ep)
    try:
        recv: dict[int, float] = {}
        sent: dict[int, float] = {}

        def on(sample: zenoh.Sample) -> None:
            recv[len(recv)] = time.perf_counter()

        _sub = session.declare_subscriber(keys.key(keys.CC), on)
        block = zenoh.CongestionControl.BLOCK
        ps = session.declare_publisher(keys.key(keys.TIME_SYNC), congestion_control=block)
        pc = session.declare_publisher(keys.key(keys.CC_RAW), congestion_control=block)
        assert wait_for(lambda: matching(ps) and matching(pc), 20)
        for t_ap, t_g in pairs(10):
            ps.put(encode(TimeSync(t_ns=t_g, source="b", t_ap_ns=t_ap)))
        time.sleep(0.5)
        n = 1000
        for i in range(n):
            sent[i] = time.perf_counter()
            pc.put(
                encode(ControlCommandRaw(0, "b", pairs(1)[0][0] + 10 * NS + i * NS // 100, (0.5,)))
            )
            time.sleep(0.01)
        wait_for(lambda: len(recv) >= n, 10)
        lat = np.array([recv[i] - sent[i] for i in range(min(n, len(recv)))]) * 1e3
        print(
            f"latency cc_raw -> time_sync -> cc (100 Hz, {len(lat)} samples): "
            f"median {np.median(lat):.2f} ms, p99 {np.percentile(lat, 99):.2f} ms, "
            f"max {lat.max():.2f} ms"
        )
        t0 = time.perf_counter()
        rc, _ = stop_service(proc)
        print(f"SIGTERM -> exit: {1e3 * (time.perf_counter() - t0):.0f} ms (rc {rc})")
    finally:
        if proc.poll() is None:
            stop_service(proc)


def replay(session: zenoh.Session, ep: str, tmp: Path) -> None:
    dur = 120.0
    src = tmp / "bench.mcap"
    n_total = 0
    with FlightLogWriter(src, FlightInfo("bench", "tp2", 0, dur, ())) as w:
        for suffix, t, msg in flight(dur):
            w.write(suffix, msg, t)
            n_total += 1
    counts = [0]
    lock = threading.Lock()

    def on(_s: zenoh.Sample) -> None:
        with lock:
            counts[0] += 1

    subs = [
        session.declare_subscriber(keys.key(s), on)
        for s in (keys.IMU, keys.GNSS_POS, keys.GNSS_VEL, keys.REFERENCE_TRUTH)
    ]
    t0 = time.perf_counter()
    proc = spawn_service(
        "ingest", ep, "--replay", str(src), "--speed", "0", "--wait-subscribers", "20"
    )
    rc = proc.wait(300)
    t1 = time.perf_counter()
    wait_for(lambda: counts[0] >= n_total, 5)
    _ = subs
    # ~1.5 s of process start and log loading are included in the wall time
    print(
        f"replay --speed 0: {n_total} samples of a {dur:.0f} s flight in {t1 - t0:.1f} s wall "
        f"(incl. start-up) = {dur / (t1 - t0):.1f}x real time, {n_total / (t1 - t0):.0f} "
        f"samples/s; received {counts[0]} (lost {n_total - counts[0]}), rc {rc}"
    )


def clock() -> None:
    m = ClockModel()
    errs = []
    for k, (t_ap, t_g) in enumerate(pairs(1800)):
        m.update(t_ap, t_g)
        if k >= 20:
            q = t_ap + NS // 2
            errs.append(abs(m.to_gps_ns(q) - true_gps(q)) / 1e6)
    e = np.array(errs)
    print(
        f"time sync (100 ppm, 1 ms jitter, outliers; 30 min of 1 Hz pairs): "
        f"mean {e.mean():.3f} ms, max {e.max():.3f} ms, rejected {m.rejected}"
    )


def main() -> None:
    import tempfile

    ep = f"tcp/127.0.0.1:{free_port()}"
    router = zenoh.open(ZenohSettings(mode="router", listen=(ep,), connect=()).to_config())
    session = zenoh.open(ZenohSettings(connect=(ep,)).to_config())
    try:
        clock()
        latency(session, ep)
        with tempfile.TemporaryDirectory() as d:
            replay(session, ep, Path(d))
    finally:
        session.close()
        router.close()


if __name__ == "__main__":
    main()
