"""``vdmnav up`` supervises its children: the restart book (back-off, start limit) and, through
the whole graph on the live simulator, a VDM killed with SIGKILL mid-flight that comes back and
publishes again from a fresh GiiNav hand-over."""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from svc_helpers import free_port, wait_for

from services.demo_graph import NavCollector
from services.supervise import GiveUp, RestartBook, RestartPolicy
from services.up import Graph, GraphOptions, commands
from shared import keys

DURATION_S, SPEED, KILL_AFTER_S = 90.0, 4.0, 10.0


def test_back_off_doubles_resets_when_stable_and_gives_up_on_a_burst() -> None:
    book = RestartBook(RestartPolicy(first_delay_s=0.5, max_delay_s=2.0, burst=5,
                                     interval_s=60.0, stable_s=30.0))  # fmt: skip
    book.started("vdm", 0.0)
    assert book.died("vdm", -9, 1.0) == 0.5
    book.started("vdm", 1.5)
    assert book.died("vdm", 1, 2.0) == 1.0
    book.started("vdm", 3.0)
    assert book.died("vdm", 1, 4.0) == 2.0
    book.started("vdm", 6.0)
    assert book.died("vdm", 1, 7.0) == 2.0  # capped
    book.started("vdm", 9.0)
    with pytest.raises(GiveUp, match=r"vdm died 5 times within 60 s \(last exit code 1\)"):
        book.died("vdm", 1, 10.0)
    # another child that ran long before dying starts over at the first delay
    book.started("giinav", 0.0)
    assert book.died("giinav", -9, 1.0) == 0.5
    book.started("giinav", 1.5)
    assert book.died("giinav", -9, 100.0) == 0.5  # ran 98.5 s: stable, and old deaths expired
    assert book.restarts == {"vdm": 4, "giinav": 2}


def test_policy_rejects_nonsense() -> None:
    with pytest.raises(ValueError, match="first_delay_s"):
        RestartPolicy(first_delay_s=0.0)
    with pytest.raises(ValueError, match="burst"):
        RestartPolicy(burst=0)


def test_killed_vdm_is_restarted_and_the_navigation_resumes(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO, logger="services.up")
    o = GraphOptions(None, tmp_path, SPEED, free_port(), cc="sync", giinav_every=10,
                     sim="short", seed=3, duration_s=DURATION_S, recorder=False)  # fmt: skip
    stop = threading.Event()
    with Graph(o) as g:
        g.start(stop)
        assert g.session is not None
        col = NavCollector(g.session, o.vehicle)
        assert wait_for(lambda: (col.drain(), len(col.rows[keys.NAV_VDM]))[1] > 0, 150)
        t0_ns = col.rows[keys.NAV_VDM][0][0].t_ns
        # killed once its own solution is KILL_AFTER_S into the flight (the graph may lag ingest)
        assert wait_for(lambda: (col.drain(), col.rows[keys.NAV_VDM][-1][0].t_ns)[1]
                        >= t0_ns + KILL_AFTER_S * 1e9, 60)  # fmt: skip
        old = g.procs["vdm"]
        old.send_signal(signal.SIGKILL)
        old.wait(5)
        col.drain()
        killed_ns = col.rows[keys.NAV_VDM][-1][0].t_ns
        assert wait_for(lambda: g.procs["vdm"] is not old, 10), "vdm not restarted"
        assert wait_for(lambda: "vdm" in g.alive(), 30), "restarted vdm not alive"
        alive_wall = time.perf_counter_ns()
        assert wait_for(lambda: (col.drain(), any(w > alive_wall and m.t_ns > killed_ns
                                                  for m, w in col.rows[keys.NAV_VDM]))[1],
                        5.0, 0.1), "no nav/vdm solution within 5 s of the restart"  # fmt: skip
        first = min(w for m, w in col.rows[keys.NAV_VDM] if w > alive_wall)
        print(f"vdm: first solution {(first - alive_wall) * 1e-9:.2f} s after the restart")
        assert g.wait_replay(stop)
        col.drain()
        st = g.status("vdm")
        codes = g.stop()
    assert g.failure is None
    assert all(c == 0 for c in codes.values()), codes
    assert g.book.restarts == {"vdm": 1}
    assert st is not None and st.counters["published"] > 100
    after = [m for m, _ in col.rows[keys.NAV_VDM] if m.t_ns > killed_ns]
    assert after and after[-1].t_ns >= col.flight_ns - 1_000_000_000  # to the flight's end
    t = np.array([m.t_ns for m in after])
    assert np.all(np.diff(t) == 10_000_000)  # every 100-Hz epoch from the resumption on
    assert f"vdm (pid {old.pid}) died with exit code -9; restarting it" in caplog.text


def _graph(tmp_path: Path, **policy: float) -> Graph:
    o = GraphOptions(None, tmp_path, sim="short", recorder=False,
                     restart=RestartPolicy(**policy))  # type: ignore[arg-type]  # fmt: skip
    return Graph(o)


def test_a_child_that_keeps_dying_fails_up_with_its_name(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """The real supervisor on real processes: one exits with 3 at once, every time."""
    stop = threading.Event()
    g = _graph(tmp_path, first_delay_s=0.05, max_delay_s=0.1, burst=3, interval_s=60.0)
    g._stop = stop
    with caplog.at_level(logging.INFO, logger="services.up"):
        g._spawn("vdm", [sys.executable, "-c", "import sys; sys.exit(3)"], dict(os.environ))
        g._spawn("giinav", [sys.executable, "-c", "import time; time.sleep(60)"], dict(os.environ))
        g.supervise()
        assert stop.wait(30), "up did not give up"
        codes = g.stop()
    assert g.failure == (f"up: vdm died 3 times within 60 s (last exit code 3): giving up "
                         f"(see {tmp_path / 'vdm.log'})")  # fmt: skip
    assert g.book.restarts == {"vdm": 2}
    assert caplog.text.count("died with exit code 3; restarting it") == 2
    assert codes["giinav"] == 0 or codes["giinav"] == -signal.SIGTERM  # stopped by up


def test_ingest_is_not_restarted_and_its_failure_fails_up(tmp_path: Path) -> None:
    stop = threading.Event()
    g = _graph(tmp_path)
    g._stop = stop
    g._spawn("ingest", [sys.executable, "-c", "import sys; sys.exit(0)"], dict(os.environ))
    g.supervise()
    g.procs["ingest"].wait(30)
    assert not stop.wait(1.0)  # a finished replay is no failure
    g._spawn("ingest", [sys.executable, "-c", "import sys; sys.exit(2)"], dict(os.environ))
    assert stop.wait(30)
    g.stop()
    assert g.failure is not None and g.failure.startswith("up: ingest exited with code 2")
    assert g.book.restarts == {}


def test_no_record_starts_no_recorder(tmp_path: Path) -> None:
    names = [n for n, _ in commands(GraphOptions(None, tmp_path, sim="short", recorder=False))]
    assert "recorder" not in names and names[0] == "router" and names[-1] == "ingest"
    assert "recorder" in [n for n, _ in commands(GraphOptions(None, tmp_path, sim="short"))]
