"""``vdmnav up`` on the live simulator: GiiNav and time sync killed with SIGKILL mid-flight (one
graph run), restarted by the supervisor; the VDM keeps navigating to the end and GiiNav
(re-aligned from scratch) publishes again to the end.

The router is not killed here: since the graph runs over mutual TLS every onboard service is a
client of it, so its restart cuts every stream for its back-off (a second or more); the VDM then
sees a gap of many seconds, its integrity monitor may declare it diverged and it waits for a
fresh GiiNav hand-over, which a GiiNav killed at the same time cannot give before this 90-s flight
ends (seen once under load). A router restart is covered by the supervisor's own tests."""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

from svc_helpers import free_port, wait_for

from services.demo_graph import NavCollector
from services.up import Graph, GraphOptions
from shared import keys

# 2x: a restarted GiiNav has ~25 s of wall time to re-align in the air before the flight ends
DURATION_S, SPEED, KILL_AFTER_S = 90.0, 2.0, 10.0
KILLED = ("giinav", "time_sync")


def test_killed_giinav_and_time_sync_come_back(tmp_path: Path) -> None:
    o = GraphOptions(None, tmp_path, SPEED, free_port(), cc="sync", giinav_every=10,
                     sim="short", seed=3, duration_s=DURATION_S, recorder=False)  # fmt: skip
    stop = threading.Event()
    with Graph(o) as g:
        g.start(stop)
        assert g.session is not None
        col = NavCollector(g.session, o.vehicle)
        assert wait_for(lambda: (col.drain(), len(col.rows[keys.NAV_VDM]))[1] > 0, 150)
        t0_ns = col.rows[keys.NAV_VDM][0][0].t_ns
        assert wait_for(lambda: (col.drain(), col.rows[keys.NAV_VDM][-1][0].t_ns)[1]
                        >= t0_ns + KILL_AFTER_S * 1e9, 60)  # fmt: skip
        old = {n: g.procs[n] for n in KILLED}
        for p in old.values():
            p.send_signal(signal.SIGKILL)
        for p in old.values():
            p.wait(5)
        killed_wall = time.perf_counter_ns()
        assert wait_for(lambda: all(g.procs[n] is not p for n, p in old.items()), 10)
        assert wait_for(lambda: set(KILLED) - {"router"} <= g.alive(), 30)
        assert g.wait_replay(stop)
        col.drain()
        codes = g.stop()
    assert g.failure is None and all(c == 0 for c in codes.values()), codes
    assert g.book.restarts == dict.fromkeys(KILLED, 1)
    vdm_after = [m for m, w in col.rows[keys.NAV_VDM] if w > killed_wall]
    gii_after = [m for m, w in col.rows[keys.NAV_GIINAV] if w > killed_wall]
    gii_first = min(w for m, w in col.rows[keys.NAV_GIINAV] if w > killed_wall)
    print(
        f"after the kills: {len(vdm_after)} nav/vdm, {len(gii_after)} nav/giinav (the first "
        f"{(gii_first - killed_wall) * 1e-9:.1f} s after the kill)"
    )
    assert vdm_after and max(m.t_ns for m in vdm_after) >= col.flight_ns - 1_000_000_000
    assert gii_after and max(m.t_ns for m in gii_after) >= col.flight_ns - 1_000_000_000
