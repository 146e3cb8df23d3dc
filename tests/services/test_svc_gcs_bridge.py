"""GCS bridge as a subprocess: solutions and reference in, a real .rrd read back with RrdReader.
Every entity is on timeline ``gps_time`` = the sample's GPS stamp [ns] (Arrow duration[ns])."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pytest
import zenoh
from rerun.chunk import RrdReader
from svc_helpers import matching, spawn_service, stop_service, wait_for
from synth import ORIGIN, T0, lla, nav, ref

from services.gcs_bridge.track import ReferenceTrack, SolutionTrack
from shared import keys
from shared.messages import encode
from shared.zenoh_session import ZenohSettings

N = 50


def test_track_interpolates_and_waits() -> None:
    r = ReferenceTrack()
    s = SolutionTrack()
    assert s.add(T0 + 5, ORIGIN, r) == []  # no reference yet: pending
    r.add(T0, ORIGIN)
    r.add(T0 + 10, np.array(lla([10.0, 0.0, 0.0])))
    errs = s.flush(r)
    assert len(errs) == 1 and abs(errs[0].horizontal_m - 5.0) < 1e-3  # ref at t0+5 is 5 m N


def test_bridge_writes_rrd(session: zenoh.Session, router_endpoint: str, tmp_path: Path) -> None:
    rrd = tmp_path / "flight.rrd"
    proc = spawn_service("gcs_bridge", router_endpoint, "--rrd", str(rrd), "--frame", "enu")
    try:
        pubs = {
            s: session.declare_publisher(
                keys.key(s), congestion_control=zenoh.CongestionControl.BLOCK
            )
            for s in (keys.REFERENCE_TRUTH, keys.NAV_VDM, keys.NAV_GIINAV)
        }
        assert wait_for(lambda: all(matching(p) for p in pubs.values()), 20)
        pubs[keys.NAV_VDM].put(b"\x92\x01\x02")  # corrupt: counted, not fatal
        for i in range(N):
            t = T0 + i * 100_000_000
            pubs[keys.REFERENCE_TRUTH].put(encode(ref(t, [2.0 * i, 0.0, -50.0])))
            pubs[keys.NAV_VDM].put(encode(nav(t, [2.0 * i + 3.0, 0.0, -50.0], "vdm")))
            pubs[keys.NAV_GIINAV].put(encode(nav(t, [2.0 * i, 4.0, -50.0], "giinav")))
        # let the bridge drain its inbox before stopping it
        wait_for(lambda: False, 1.0)
    finally:
        rc, err = stop_service(proc)
    assert rc == 0, err
    rows: dict[str, int] = {}
    values: dict[str, list[float]] = {}
    vdm_points: list[tuple[int, list[float]]] = []
    for chunk in RrdReader(rrd).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
        batch = chunk.to_record_batch()
        if "Scalars:scalars" in batch.schema.names:
            col = batch.column("Scalars:scalars").to_pylist()
            values.setdefault(chunk.entity_path, []).extend(v[0] for v in col)
        if chunk.entity_path == "/world/vdm":
            times = gps_ns(batch)
            pts = [p[0] for p in batch.column("Points3D:positions").to_pylist()]
            vdm_points.extend(zip(times, pts, strict=True))
    vdm_points.sort(key=lambda tp: tp[0])  # by GPS time
    assert [t for t, _ in vdm_points] == [T0 + i * 100_000_000 for i in range(N)]  # the stamps
    pos = np.array([p for _, p in vdm_points])
    # ENU about the first reference sample: E = 0, N = 2 i + 3, U = 0
    assert np.allclose(pos[:, 0], 0.0, atol=0.01) and np.allclose(pos[:, 2], 0.0, atol=0.01)
    assert np.allclose(pos[:, 1], 2.0 * np.arange(N) + 3.0, atol=0.01)
    assert rows["/world/reference"] == N
    assert rows["/world/vdm"] == N and rows["/world/giinav"] == N
    assert np.allclose(values["/error/vdm/horizontal"], 3.0, atol=0.01)
    assert np.allclose(values["/error/giinav/horizontal"], 4.0, atol=0.01)
    assert np.allclose(values["/error/vdm/sigma_h"], np.hypot(2.0, 2.0))
    assert "rejected payload #1" in err
    assert len(RrdReader(rrd).blueprints()) == 1


def gps_ns(batch: pa.RecordBatch) -> list[int]:
    """The ``gps_time`` column of a chunk's rows as integer GPS ns."""
    col = batch.column("gps_time")
    assert col.type == pa.duration("ns"), col.type
    return [int(t) for t in col.cast(pa.int64()).to_pylist()]


def scalars(rrd: Path) -> dict[str, list[tuple[int, float]]]:
    """(GPS time [ns], value) of every Scalars entity of a recording, by time."""
    out: dict[str, list[tuple[int, float]]] = {}
    for chunk in RrdReader(rrd).stream():
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names:
            continue
        times = gps_ns(batch)
        vals = [v[0] for v in batch.column("Scalars:scalars").to_pylist()]
        out.setdefault(chunk.entity_path, []).extend(zip(times, vals, strict=True))
    return {k: sorted(v) for k, v in out.items()}


def test_outage_start_and_end_are_logged(
    session: zenoh.Session, client_settings: ZenohSettings, tmp_path: Path
) -> None:
    """A timed outage logs 1 at its start and 0 at its end once the flight passes it; a stop
    command logs 0 at once; the VDM's coasting flag is logged at each change."""
    from services.gcs_bridge.rerun_log import RerunLog
    from services.gcs_bridge.service import GcsBridge
    from shared.messages import GnssOutageCommand
    from shared.service import ServiceConfig

    rrd = tmp_path / "outage.rrd"
    out = RerunLog(rrd)
    s = 10**9
    with GcsBridge(session, ServiceConfig(name="gcs_bridge", zenoh=client_settings), out) as br:

        def put(suffix: str, msg: Any) -> None:
            br.handle(keys.key(suffix), encode(msg))

        for i in range(81):  # 8 s of reference and VDM at 10 Hz
            t = T0 + i * s // 10
            if i == 5:  # 2 s outage from flight time 1 s
                put(keys.CMD_GNSS_OUTAGE, GnssOutageCommand(t, "cli", True, 2.0, T0 + s))
            if i == 50:  # an outage until stopped, from now (5 s) ...
                put(keys.CMD_GNSS_OUTAGE, GnssOutageCommand(t, "cli", True, 0.0))
            if i == 60:  # ... stopped at 6 s
                put(keys.CMD_GNSS_OUTAGE, GnssOutageCommand(t, "cli", False, 0.0))
            put(keys.REFERENCE_TRUTH, ref(t, [2.0 * i, 0.0, -50.0]))
            coasting = 12 <= i < 33
            sol = dataclasses.replace(nav(t, [2.0 * i, 0.0, -50.0], "vdm"), coasting=coasting)
            put(keys.NAV_VDM, sol)
    out.close()
    got = scalars(rrd)
    outage = [((t - T0) / s, v) for t, v in got["/status/outage"]]
    assert outage == [(1.0, 1.0), (3.0, 0.0), (4.9, 1.0), (5.9, 0.0)]
    flags = [((t - T0) / s, v) for t, v in got["/status/vdm/coasting"]]
    assert flags == [(pytest.approx(1.2), 1.0), (pytest.approx(3.3), 0.0)]


def _replay(step: int = 10**7, seconds: float = 9.0) -> list[tuple[str, Any]]:
    """A flight as (key suffix, message): VDM at 100 Hz with a horizontal error of
    ``3 + (k % 7) / 10`` m (the value names the sample), reference at 10 Hz, an outage command
    (from GPS time T0 + 5 s for 2 s) put at 3 s, the VDM coasting from 5 s to 7 s."""
    from shared.messages import GnssOutageCommand

    out: list[tuple[str, Any]] = []
    for k in range(round(seconds * 1e9 / step) + 1):
        t = T0 + k * step
        if k * step == 3 * 10**9:
            out.append(
                (keys.CMD_GNSS_OUTAGE, GnssOutageCommand(t, "cli", True, 2.0, T0 + 5 * 10**9))
            )
        if k % 10 == 0:
            out.append((keys.REFERENCE_TRUTH, ref(t, [0.2 * k, 0.0, -50.0])))
        sol = nav(t, [0.2 * k + 3.0 + (k % 7) / 10, 0.0, -50.0], "vdm")
        coasting = 5 * 10**9 <= k * step < 7 * 10**9
        out.append((keys.NAV_VDM, dataclasses.replace(sol, coasting=coasting)))
    return out


def _bridge_rrd(
    session: zenoh.Session, settings: ZenohSettings, rrd: Path, msgs: list[tuple[str, Any]]
) -> None:
    """One bridge (10 Hz per source) fed ``msgs`` in order, its recording closed."""
    from services.gcs_bridge.rerun_log import RerunLog
    from services.gcs_bridge.service import GcsBridge
    from shared.service import ServiceConfig

    out = RerunLog(rrd)
    with GcsBridge(session, ServiceConfig(name="gcs_bridge", zenoh=settings), out) as br:
        for suffix, msg in msgs:
            br.handle(keys.key(suffix), encode(msg))
    out.close()


def test_bridges_started_apart_share_the_flight_time_base(
    session: zenoh.Session, client_settings: ZenohSettings, tmp_path: Path
) -> None:
    """Two bridges on the same flight, one from its start, one joining 2.37 s late (its first
    reference then is at 2.4 s): the outage start and end, the coasting changes and the same
    VDM samples (with the same errors) are at the same GPS time in both recordings."""
    msgs = _replay()
    late_from = next(i for i, (_, m) in enumerate(msgs) if m.t_ns == T0 + 2_370_000_000)
    early, late = tmp_path / "early.rrd", tmp_path / "late.rrd"
    _bridge_rrd(session, client_settings, early, msgs)
    _bridge_rrd(session, client_settings, late, msgs[late_from:])
    a, b = scalars(early), scalars(late)
    s = 10**9
    assert a["/status/outage"] == b["/status/outage"] == [(T0 + 5 * s, 1.0), (T0 + 7 * s, 0.0)]
    assert a["/status/vdm/coasting"] == b["/status/vdm/coasting"]
    assert [t for t, _ in b["/status/vdm/coasting"]] == [T0 + 5 * s, T0 + 7 * s]
    err_a, err_b = dict(a["/error/vdm/horizontal"]), dict(b["/error/vdm/horizontal"])
    # 10 Hz slots of GPS time: both keep the samples on the 100 ms grid from 2.4 s on (the late
    # one's 2.37-2.39 s came before its first reference: unmatched, not logged)
    assert sorted(err_b) == [T0 + k * s // 10 for k in range(24, 91)]
    assert sorted(err_a) == [T0 + k * s // 10 for k in range(91)]
    for t, e in err_b.items():
        k = (t - T0) // 10**7
        assert e == pytest.approx(err_a[t], abs=1e-6) == pytest.approx(3 + (k % 7) / 10, abs=1e-3)


def test_rrd_is_written_without_the_in_memory_chunk_manifest(tmp_path: Path) -> None:
    """The bridge's ``.rrd`` has no footer: rerun keeps the footer's manifest of every chunk
    in memory until the file is closed (the bridge grew ~2 MB a minute of wall time, ``python
    -m services.bench soak``); without it the memory stays bounded. The file still reads back
    whole; ``footer=True`` still writes one."""
    import time

    from rerun_bindings import check_for_rrd_footer

    from services.gcs_bridge.rerun_log import RerunLog

    paths = {False: tmp_path / "bounded.rrd", True: tmp_path / "footer.rrd"}
    for footer, rrd in paths.items():
        out = RerunLog(rrd, footer=footer)
        for i in range(N):  # several batcher flushes (200 ms): several chunks
            out.position("vdm", T0 + i * 10**8, np.array([1.0 * i, 0.0, -50.0]))
            if i % 10 == 0:
                time.sleep(0.25)
        out.close()
        rows = sum(c.num_rows for c in RrdReader(rrd).stream() if c.entity_path == "/world/vdm")
        assert rows == N, (footer, rows)
        assert check_for_rrd_footer(rrd) is footer
