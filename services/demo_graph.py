"""``vdmnav demo --graph``: the whole graph on a flight at accelerated time, with a scripted
GNSS outage put on ``cmd/gnss_outage`` at a flight time; the VDM and GiiNav solutions arriving
on ``nav/*`` become a solution file (methods ``vdm``, ``ins``, plus ``dead_reckoning`` computed
offline on the same flight and outage) that ``vdmnav evaluate`` reads.
"""

from __future__ import annotations

import queue
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from services.gcs_bridge.serve_address import ServeAddress
from services.up import Graph, GraphOptions, qgc_extra
from services.vdm.service import NAV_VDM_REPLAY
from shared import keys
from shared.commands import ack_key
from shared.messages import (
    CommandAck,
    GnssOutageCommand,
    MessageError,
    NavSolution,
    decode,
    encode,
)
from vdm_estimator.solution import Solution

NAV_KEYS = (keys.NAV_VDM, NAV_VDM_REPLAY, keys.NAV_GIINAV)
OUTAGE_RETRY_S = 1.0  # the scripted outage is put again after this long without an answer


class NavCollector:
    """Subscribes ``nav/vdm``, ``nav/vdm/replay``, ``nav/giinav`` and ``sensor/imu`` (flight
    clock); callbacks only queue the payload (decoded in :meth:`drain`)."""

    def __init__(self, session: zenoh.Session, vehicle: str) -> None:
        self.q: queue.SimpleQueue[tuple[str, bytes, int]] = queue.SimpleQueue()
        self.flight_ns = 0
        self.rows: dict[str, list[tuple[NavSolution, int]]] = {k: [] for k in NAV_KEYS}
        self.imu_wall: dict[int, int] = {}
        self.gnss_ns: list[int] = []  # stamps of the GNSS fixes ingest published
        self.rejected = 0
        self._subs = [
            session.declare_subscriber(keys.key(s, vehicle), self._cb(s))
            for s in (*NAV_KEYS, keys.IMU, keys.GNSS_POS)
        ]

    def _cb(self, suffix: str) -> Any:
        q = self.q

        def on(sample: zenoh.Sample) -> None:
            q.put((suffix, sample.payload.to_bytes(), time.perf_counter_ns()))

        return on

    def drain(self) -> None:
        """Decode everything queued so far."""
        while True:
            try:
                suffix, data, wall = self.q.get_nowait()
            except queue.Empty:
                return
            try:
                msg = decode(data)
            except MessageError:
                self.rejected += 1
                continue
            if suffix == keys.IMU:
                self.flight_ns = max(self.flight_ns, msg.t_ns)
                self.imu_wall[msg.t_ns] = wall
            elif suffix == keys.GNSS_POS:
                self.gnss_ns.append(msg.t_ns)
            elif isinstance(msg, NavSolution):
                self.rows[suffix].append((msg, wall))

    def final_vdm(self) -> list[NavSolution]:
        """The last solution of every VDM epoch (real-time, then back-propagated), by time."""
        last: dict[int, tuple[int, NavSolution]] = {}
        for m, wall in self.rows[keys.NAV_VDM] + self.rows[NAV_VDM_REPLAY]:
            if m.t_ns not in last or wall >= last[m.t_ns][0]:
                last[m.t_ns] = (wall, m)
        return [last[t][1] for t in sorted(last)]

    def latency_ms(self) -> np.ndarray:
        """Wall time from the IMU sample's arrival here to the ``nav/vdm`` epoch of its stamp."""
        out = [(w - self.imu_wall[m.t_ns]) * 1e-6 for m, w in self.rows[keys.NAV_VDM]
               if m.t_ns in self.imu_wall]  # fmt: skip
        return np.array(out)


#: services whose lost samples change the navigation result
NAVIGATION = ("time_sync", "giinav", "vdm")


def drop_line(dropped: dict[str, int]) -> str:
    """The demo's line on lost samples (inbox overflow counted by each service). Losses of the
    navigation chain (time sync, the estimators) change the table; losses of the recorder or
    the GCS bridge only leave the traffic log or the rerun recording incomplete."""
    lost = {n: c for n, c in dropped.items() if c != 0}
    if not lost:
        return f"graph: no sample dropped ({', '.join(sorted(dropped))} report 0)"

    def what(names: dict[str, int]) -> str:
        return ", ".join(
            f"{n} {c}" if c >= 0 else f"{n} no status" for n, c in sorted(names.items())
        )

    nav = {n: c for n, c in lost.items() if n in NAVIGATION}
    side = {n: c for n, c in lost.items() if n not in NAVIGATION}
    lines = []
    if nav:
        lines.append(f"graph: SAMPLES DROPPED ({what(nav)}): the table is not the offline result;"
                     " lower --speed")  # fmt: skip
    if side:
        lines.append(f"graph: samples dropped by {what(side)} (not navigation: the traffic log /"
                     " rerun recording are incomplete; the table is unaffected)")  # fmt: skip
    return "\n".join(lines)


def arrays(sols: list[NavSolution], vdm: bool) -> dict[str, np.ndarray]:
    """Solution-file arrays of NavSolutions (``docs/solution-format.md``)."""
    sig = [(*s.sigma_pos_ned, *s.sigma_vel_n, *s.sigma_att) if vdm else s.sigma_pos_ned
           for s in sols]  # fmt: skip
    out = {
        "t_ns": np.array([s.t_ns for s in sols], np.int64),
        "lla": np.array([s.lla for s in sols]).reshape(-1, 3),
        "v_n": np.array([s.v_n for s in sols]).reshape(-1, 3),
        "q_nb": np.array([s.q_nb for s in sols]).reshape(-1, 4),
        "sigma": np.array(sig).reshape(len(sols), -1),
    }
    if vdm:
        out["n_state"] = np.array([s.n_state for s in sols], np.int64)
        out["wind_n"] = np.array([s.wind_n for s in sols]).reshape(-1, 3)
        # as the offline runner records them: flags, mode = coasting | health resets << 1
        out["health"] = np.array([s.health for s in sols], np.int64)
        out["mode"] = np.array([int(s.coasting) | (s.health_resets << 1) for s in sols], np.int64)
    return out


def put_outage(
    session: zenoh.Session, vehicle: str, duration_s: float, start_t_ns: int = 0
) -> None:
    """The scripted outage: one reliable put on ``cmd/gnss_outage`` (from flight time
    ``start_t_ns``, 0 = on arrival)."""
    cmd = GnssOutageCommand(t_ns=0, source="demo_graph", active=True, duration_s=duration_s,
                            start_t_ns=start_t_ns)  # fmt: skip
    session.put(keys.key(keys.CMD_GNSS_OUTAGE, vehicle), encode(cmd),
                congestion_control=zenoh.CongestionControl.BLOCK)  # fmt: skip


def collect_with_outage(g: Graph, col: NavCollector, at_ns: int, outage_s: float) -> bool:
    """Collect solutions while ingest runs, with an outage of ``outage_s`` flight seconds from
    flight time ``at_ns`` (scheduled, so its flight time does not depend on how fast the put or
    the solutions travel). The put is repeated every ``OUTAGE_RETRY_S`` until ingest accepts it
    on ``ack/ingest`` (a put before ingest subscribed is lost; the collector's own flight clock
    is not waited for: a starved collector saw it too late at high speeds). Returns whether it
    was accepted."""
    assert g.session is not None
    acks: queue.SimpleQueue[bytes] = queue.SimpleQueue()
    key = keys.key(ack_key("ingest"), g.o.vehicle)
    sub = g.session.declare_subscriber(key, lambda sample: acks.put(sample.payload.to_bytes()))
    injected, next_put = False, 0.0
    try:
        while g.procs["ingest"].poll() is None:
            time.sleep(0.01)
            col.drain()
            if not injected and time.monotonic() >= next_put:
                put_outage(g.session, g.o.vehicle, outage_s, at_ns)
                next_put = time.monotonic() + OUTAGE_RETRY_S
            while not injected and not acks.empty():
                injected = _accepted_outage(acks.get())
    finally:
        sub.undeclare()
    return injected


def _accepted_outage(payload: bytes) -> bool:
    try:
        ack = decode(payload)
    except MessageError:
        return False
    return isinstance(ack, CommandAck) and ack.command == keys.CMD_GNSS_OUTAGE and ack.accepted


def run_graph_demo(
    flight: Path,
    out_dir: Path,
    speed: float = 10.0,
    outage_at_s: float = 45.0,
    outage_s: float = 20.0,
    port: int = 17447,
    cc: str = "sync",
    giinav_every: int = 2,
    dead_reckoning: bool = True,
    qgc: str | None = None,
    nice: int = 0,
    rerun_serve: ServeAddress | None = None,
) -> dict[str, Any]:
    """Run the graph on ``flight`` at ``speed`` x real time, inject an outage of ``outage_s``
    flight seconds at ``outage_at_s`` after the flight's start, collect the solutions; with
    ``rerun_serve`` the GCS bridge also serves the live view there.

    Returns paths ``rrd``, ``solution``, ``record`` and ``codes`` (exit codes), ``latency_ms``
    (per-epoch arrival latency array), ``collector`` (the :class:`NavCollector`)."""
    from shared.flightlog import read_flight

    info = read_flight(flight).info
    o = GraphOptions(Path(flight), Path(out_dir), speed, port, cc=cc, giinav_every=giinav_every,
                     extra=qgc_extra(qgc), nice=nice, rerun_serve=rerun_serve)  # fmt: skip
    a_ns = info.t0_ns + round(outage_at_s * 1e9)  # the outage's start, flight time
    stop = threading.Event()
    with Graph(o) as g:
        assert g.session is None
        g.start(stop)
        assert g.session is not None
        col = NavCollector(g.session, o.vehicle)
        injected = collect_with_outage(g, col, a_ns, outage_s)
        g.wait_replay(stop)
        col.drain()
        dropped = g.dropped()
        codes = g.stop()
    col.drain()
    meta = {"flight": str(flight), "scenario": info.scenario, "platform": info.platform,
            "t0_ns": info.t0_ns, "outages": [[outage_at_s, outage_s]],
            "graph_speed": speed, "graph_dropped": dropped}  # fmt: skip
    print(drop_line(dropped), flush=True)
    if not injected:
        print("graph: the outage was NOT injected: ingest never accepted it", flush=True)
    leaked = [t for t in col.gnss_ns if a_ns <= t < a_ns + round(outage_s * 1e9)]
    if injected and leaked:
        print(f"graph: the outage started late: ingest published {len(leaked)} fixes in it, the "
              f"last at +{(max(leaked) - a_ns) * 1e-9:.1f} s (its put was accepted after that "
              "flight time: replay too fast for this machine), so the graph's outage was shorter "
              "than the offline one", flush=True)  # fmt: skip
    sol = Solution(meta)
    vdm, gii = col.final_vdm(), [m for m, _ in col.rows[keys.NAV_GIINAV]]
    if vdm:
        sol.add("vdm", **arrays(vdm, True))
    if gii:
        sol.add("ins", **arrays(gii, False))
    if dead_reckoning:
        _add_dead_reckoning(sol, flight, info.platform, outage_at_s, outage_s)
    path = Path(out_dir) / "graph_solution.npz"
    sol.save(path)
    return {"rrd": o.rrd, "solution": path, "record": o.record, "codes": codes, "dropped": dropped,
            "injected": injected,
            "latency_ms": col.latency_ms(), "collector": col}  # fmt: skip


def _add_dead_reckoning(sol: Solution, flight: Path, platform: str, a: float, d: float) -> None:
    """Wind-relative dead reckoning (an offline baseline, not a service) for the table."""
    from shared.flightlog import read_flight
    from vdm_estimator.config import load_platform_config
    from vdm_estimator.navigate_methods import navigate_methods

    cfg = load_platform_config(platform)
    dr = navigate_methods(read_flight(flight), cfg, [(a, d)], ("dead_reckoning",))
    if "dead_reckoning" in dr.methods:
        sol.add("dead_reckoning", **dr.methods["dead_reckoning"])
