"""The whole graph (``services.up``) on a short simulated flight: GiiNav hands over to the VDM
estimator, an outage is put on ``cmd/gnss_outage``, corrupt samples are injected, every process
exits 0, the hand-over epoch is the offline runner's and the VDM solution equals the offline
runner's within 6 m (see ``_assert_equals_offline``)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh
from rerun.chunk import RrdReader
from svc_helpers import REPO, free_port

from services.demo_graph import NavCollector, put_outage
from services.up import Graph, GraphOptions
from shared import keys
from shared.earth import lla_to_ned
from shared.flightlog import read_flight

DURATION_S, SPEED, OUTAGE_AT_S, OUTAGE_S = 40.0, 8.0, 30.0, 5.0


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 40 s 'short' scenario flight at 100 Hz IMU."""
    path = tmp_path_factory.mktemp("est") / "short.mcap"
    cmd = [sys.executable, "-m", "vdm_estimator.cli", "simulate", "--scenario", "short",
           "--duration", str(DURATION_S), "--imu-rate", "100", "-o", str(path)]  # fmt: skip
    subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, timeout=120)
    return path


def test_graph_end_to_end(flight: Path, tmp_path: Path) -> None:
    info = read_flight(flight).info
    o = GraphOptions(flight, tmp_path, SPEED, free_port(), cc="log", giinav_every=10)
    stop = threading.Event()
    with Graph(o) as g:
        g.start(stop)
        assert g.session is not None
        col = NavCollector(g.session, o.vehicle)
        injected = corrupted = False
        fake = zenoh.open(o.session_settings("ingest").to_config())
        while g.procs["ingest"].poll() is None:
            time.sleep(0.01)
            col.drain()
            if not corrupted and col.flight_ns - info.t0_ns >= 5e9:  # routes exist by now
                # corrupt samples: garbage, an empty map on sensor keys (from a holder of
                # ingest's certificate: the router's ACL refuses sensor keys from others)
                for _ in range(5):
                    fake.put(keys.key(keys.IMU), b"\xc1garbage")
                    fake.put(keys.key(keys.GNSS_POS), b"\x80")
                corrupted = True
            if not injected and corrupted:  # scheduled: starts at its flight time exactly
                put_outage(g.session, o.vehicle, OUTAGE_S, info.t0_ns + round(OUTAGE_AT_S * 1e9))
                injected = True
        fake.close()
        assert g.wait_replay(stop)
        col.drain()
        st_vdm, st_gii = g.status("vdm"), g.status("giinav")
        codes = g.stop()
    assert injected and all(c == 0 for c in codes.values()), codes
    assert st_vdm is not None and st_gii is not None
    assert st_vdm.counters["rejected"] >= 10 and st_gii.counters["rejected"] >= 10
    # rates: one VDM solution per 10 ms epoch after the hand-over, GiiNav at 10 Hz here
    vdm = col.final_vdm()
    t = np.array([m.t_ns for m in vdm])
    assert len(vdm) > 100 and np.all(np.diff(t) == 10_000_000)
    span_s = (t[-1] - t[0]) * 1e-9
    assert len(col.rows[keys.NAV_VDM]) >= 0.95 * span_s * 100
    gt = np.array([m.t_ns for m, _ in col.rows[keys.NAV_GIINAV]])
    assert len(gt) >= 0.95 * (gt[-1] - gt[0]) * 1e-9 * 10
    # the outage was applied: GNSS withheld for 5 s of flight at 5 Hz
    log = read_flight(o.record)
    withheld = log.count(keys.REFERENCE_GNSS_POS) - log.count(keys.GNSS_POS)
    assert withheld == 25, withheld
    assert all(np.all(np.isfinite(m.lla)) for m in vdm)
    _assert_equals_offline(flight, vdm)
    _assert_rrd(o.rrd)


def _assert_equals_offline(flight: Path, vdm: list) -> None:  # type: ignore[type-arg]
    from vdm_estimator.config import load_platform_config
    from vdm_estimator.navigate import run_navigation

    f = read_flight(flight)
    t0 = f.info.t0_ns
    span = (t0 + round(OUTAGE_AT_S * 1e9), t0 + round((OUTAGE_AT_S + OUTAGE_S) * 1e9))
    raw = run_navigation(f.messages(), load_platform_config("tp2"), [span])
    t = np.array([m.t_ns for m in vdm])
    common, i, j = np.intersect1d(raw["t_ns"], t, return_indices=True)
    assert int(raw["t_ns"][0]) == int(t[0])  # the same hand-over epoch as offline
    assert len(common) >= len(t) - 30
    ref = raw["lla"][i[0]]
    err = [np.linalg.norm(lla_to_ned(raw["lla"][a], ref) - lla_to_ned(np.array(vdm[b].lla), ref))
           for a, b in zip(i, j, strict=True)]  # fmt: skip
    # Stated tolerance: the hand-over is the offline runner's (GiiNav receives the sensors in
    # publish order through one subscriber), but commands reach the VDM from another subscriber
    # in a varying order, so some are late and back-propagated (result-neutral in the core
    # since it restores the bookkeeping outside x/P), but a late command is also used by the
    # epochs run before it arrived only after the back-propagation, and the outage start
    # (a Zenoh put) is applied by ingest at a stamp that varies by a few samples.
    # Measured (5 s outage): median 6-8 cm, max 0.46-2.9 m over 4 runs at a load of 5-10
    # (before the core restored that bookkeeping); without an outage, on the live simulator,
    # 0.000 m (tests/services/test_svc_up_sim.py).
    print(
        f"graph vs offline: hand-over {(int(t[0]) - int(raw['t_ns'][0])) / 1e6:+.0f} ms, "
        f"median {np.median(err):.3f} m, max {max(err):.3f} m"
    )
    assert max(err) < 6.0, max(err)


def _assert_rrd(rrd: Path) -> None:
    rows: dict[str, int] = {}
    for chunk in RrdReader(rrd).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    assert rows.get("/world/vdm", 0) > 100 and rows.get("/world/giinav", 0) > 10
    assert rows.get("/world/reference", 0) > 100
