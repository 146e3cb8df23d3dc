"""``vdmnav up --sim``: the whole graph fed by the live simulator instead of a replay.

The live simulator's messages are bit-identical to the one-shot simulator's
(``tests/sim/test_live.py``), so the VDM solution through the graph is compared with the
offline runner on the same flight written by ``simulate``, with the outage the graph actually
applied (the GNSS samples ingest withheld, read back from the recorder), commands re-tagged by
the time-sync service as in the demo: stated tolerance 6 m as in ``test_svc_estimators``.
Measured: max 0.05-0.09 m with the 12 s outage.

Speed 4, not 8: once in five fresh-clone suites (round 13) the graph was 11.6 m off at 8x,
its counts not recorded. The likeliest cause: the VDM service keeps 1 s of flight
(``retention_s``) for back-propagation, so at 8x a 125-ms stall of the extra time-sync hop
makes commands too old to replay (with both cores busy, ``too_old`` reached 22 at 8x; max error
0.07 m there). At 4x the margin is 250 ms of wall-clock; a failure now names the service's
late, replayed, too-old and missed counts. (A service change that published before running
the manager's epochs diverged by kilometres over rtf15's 8-minute outage through the graph and
still passed this test: it is not a guard against that; ``make demo`` showed it.)"""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
from svc_helpers import REPO, free_port

from services.demo_graph import NavCollector, collect_with_outage
from services.up import Graph, GraphOptions
from shared import keys
from shared.earth import lla_to_ned
from shared.flightlog import read_flight
from vdm_estimator.config import load_platform_config
from vdm_estimator.navigate import run_navigation
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

DURATION_S, SPEED, OUTAGE_AT_S, OUTAGE_S = 60.0, 4.0, 40.0, 12.0


def test_graph_on_the_live_simulator(tmp_path: Path) -> None:
    flight = tmp_path / "offline.mcap"
    write_flight(simulate("short", SimSettings(seed=3, duration_s=DURATION_S)), flight)
    t0_ns = read_flight(flight).info.t0_ns
    o = GraphOptions(None, tmp_path, SPEED, free_port(), cc="sync", giinav_every=10,
                     sim="short", seed=3, duration_s=DURATION_S)  # fmt: skip
    stop = threading.Event()
    with Graph(o) as g:
        g.start(stop)
        assert g.session is not None
        col = NavCollector(g.session, o.vehicle)
        injected = collect_with_outage(g, col, t0_ns + round(OUTAGE_AT_S * 1e9), OUTAGE_S)
        assert g.wait_replay(stop)
        col.drain()
        st_in = g.status("vdm")
        st_router = g.status("router")  # TLS + access control as deployed
        codes = g.stop()
    assert all(c == 0 for c in codes.values()), codes
    assert st_in is not None and st_in.counters["published"] > 100
    assert st_router is not None and st_router.counters["unknown_identity"] == 0, st_router
    vdm = col.final_vdm()
    t = np.array([m.t_ns for m in vdm])
    assert len(vdm) > 100 and np.all(np.diff(t) == 10_000_000)
    rec = read_flight(o.record)
    assert rec.count(keys.IMU) == int(DURATION_S * 100)  # 100 Hz IMU, none lost
    ref = np.array([m.t_ns for m in rec.stream(keys.REFERENCE_GNSS_POS)])
    withheld = np.setdiff1d(ref, [m.t_ns for m in rec.stream(keys.GNSS_POS)])
    assert injected and 55 <= len(withheld) <= 65, len(withheld)  # 12 s of 5 Hz GNSS
    window = [(int(withheld.min()), int(withheld.max()) + 1)]
    raw = run_navigation(read_flight(flight).messages(), load_platform_config("tp2"), window)
    common, i, j = np.intersect1d(raw["t_ns"], t, return_indices=True)
    assert int(raw["t_ns"][0]) == int(t[0])  # the offline runner's hand-over epoch
    assert len(common) >= len(t) - 30
    ref = raw["lla"][i[0]]
    err = [np.linalg.norm(lla_to_ned(raw["lla"][a], ref) - lla_to_ned(np.array(vdm[b].lla), ref))
           for a, b in zip(i, j, strict=True)]  # fmt: skip
    print(f"live sim graph vs offline: median {np.median(err):.3f} m, max {max(err):.3f} m")
    c = st_in.counters
    assert max(err) < 6.0, (max(err), {k: c[k] for k in ("late", "replayed", "too_old", "missed")})


def test_up_needs_exactly_one_source(tmp_path: Path) -> None:
    run = [sys.executable, "-m", "vdm_estimator.cli", "up", "-o", str(tmp_path)]
    for extra in ([], [str(tmp_path / "f.mcap"), "--sim", "short"]):
        cp = subprocess.run(run + extra, cwd=REPO, capture_output=True, text=True, timeout=60)
        assert cp.returncode == 2 and "--sim scenario" in cp.stderr, cp.stderr
    cp = subprocess.run(run + ["--sim", "nosuch"], cwd=REPO, capture_output=True, text=True,
                        timeout=60)  # fmt: skip
    assert cp.returncode == 2 and "unknown scenario" in cp.stderr, cp.stderr


def test_up_qgc_speaks_mavlink_from_the_graph(tmp_path: Path) -> None:
    """``vdmnav up --qgc URL``: the graph's GCS bridge sends the VDM's solution over MAVLink
    (a pymavlink listener on real UDP sees heartbeats and positions near the flight's)."""
    from pymavlink import mavutil

    port = free_port()
    qgc: Any = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common"
    )
    run = [sys.executable, "-m", "vdm_estimator.cli", "up", "--sim", "short", "--duration", "40",
           "--speed", "4", "--exit-after-replay", "--no-record", "-o", str(tmp_path),
           "--port", str(free_port()), "--qgc", f"udpout:127.0.0.1:{port}"]  # fmt: skip
    proc = subprocess.Popen(run, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    seen: dict[str, int] = {}
    lat: list[float] = []
    try:
        while proc.poll() is None:
            msg = qgc.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                continue
            seen[msg.get_type()] = seen.get(msg.get_type(), 0) + 1
            if msg.get_type() == "GLOBAL_POSITION_INT":
                lat.append(msg.lat * 1e-7)
        out = proc.communicate(timeout=60)[0].decode()
    finally:
        if proc.poll() is None:
            proc.kill()
        qgc.close()
    assert proc.returncode == 0, out[-2000:]
    assert seen.get("HEARTBEAT", 0) >= 3 and seen.get("ATTITUDE", 0) >= 5, seen
    assert len(lat) >= 5 and np.ptp(lat) < 0.1, (len(lat), lat[:3])  # one flight's area
