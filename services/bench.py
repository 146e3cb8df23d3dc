"""Benchmarks of the whole service graph (issue 6 sec. 6): ``python -m services.bench``.

- ``latency FLIGHT [--speed 1]``: the graph (``services.up``) replays a flight; a collector peer
  timestamps every ``sensor/imu`` sample and every ``nav/vdm`` / ``nav/giinav`` solution on
  arrival; latency = arrival of the solution of a stamp - arrival of the IMU sample of that
  stamp (both through the router, so the publish -> collector hop cancels to first order).
  Median, p99, max in ms.
- ``speed FLIGHT --speeds 5,8,10``: the graph at each speed; after the drain it reads every
  service's status and reports the ``dropped`` counters (inbox overflow), the VDM's
  ``late``/``rollbacks``/``shed_epochs``, every service's inbox peak (its status samples) and
  the lag: how long after the replay's end the graph drained. The fastest speed quoted as
  lossless is one with nothing dropped and every inbox peak under half the inbox
  (:func:`verdict`: at least 50 % margin).
- ``resources FLIGHT [--speed 1]``: CPU time (``/proc/<pid>/stat`` utime+stime) and memory
  (``/proc/<pid>/status`` VmHWM, VmRSS) of each process at the end of the replay.
- ``soak FLIGHT [--speed 1] [--rss-every 30] [--warmup 120] [--limit S]``: the graph replays
  the flight (for at most ``--limit`` wall seconds) while every process's VmRSS is sampled
  every ``--rss-every`` seconds; per process the RSS at the end of the warm-up (hand-over,
  numba compilation), at the end, and the least-squares slope [MB/min] over the samples after
  the warm-up, plus the inbox peak (every status sample's ``inbox``) and the ``dropped``
  counters. ``--json FILE`` holds the series (``services.soak``).

Every command prints one table; ``--json FILE`` also writes the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from services.demo_graph import NavCollector
from services.soak import InboxWatch, add_soak_args, soak_main, status_mb
from services.up import Graph, GraphOptions, free_port
from shared import keys
from shared.service import INBOX_SIZE

CLK_TCK = os.sysconf("SC_CLK_TCK")
SETTLE_S = 5.0  # latency statistics "steady": solutions this long after the first [s]
MARGIN = 0.5  # lossless "with margin": every inbox peak under this fraction of the inbox


def verdict(dropped: dict[str, int], peaks: dict[str, int], capacity: int = INBOX_SIZE) -> str:
    """``lossless`` (nothing dropped, every inbox peak under ``MARGIN`` of ``capacity``),
    ``lossless, margin under 50 %`` or ``lossy`` (a service dropped samples or reported none)."""
    if any(n != 0 for n in dropped.values()):
        return "lossy"
    if any(p >= MARGIN * capacity for p in peaks.values()):
        return "lossless, margin under 50 %"
    return "lossless"


def percentiles(a: np.ndarray) -> dict[str, float]:
    """n, median, p99, max of a latency array [ms] (NaN when empty)."""
    if a.size == 0:
        return {"n": 0, "median_ms": float("nan"), "p99_ms": float("nan"), "max_ms": float("nan")}
    return {"n": int(a.size), "median_ms": float(np.median(a)),
            "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max())}  # fmt: skip


def solution_latency_ms(col: NavCollector, suffix: str) -> np.ndarray:
    """(stamp [ns], arrival of the ``suffix`` solution of that stamp - arrival of its IMU
    sample [ms]) rows, shape (n, 2)."""
    rows = col.rows[suffix]
    out = [(m.t_ns, (w - col.imu_wall[m.t_ns]) * 1e-6) for m, w in rows if m.t_ns in col.imu_wall]
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def latencies(col: NavCollector, out_dir: Path) -> dict[str, dict[str, float]]:
    """Latency statistics of ``nav/vdm`` and ``nav/giinav``: all solutions, and the steady
    state (solutions stamped ``SETTLE_S`` after each stream's first, i.e. without the VDM's
    catch-up on the samples kept during its build). Raw rows go to ``out_dir/latency.npz``."""
    out: dict[str, dict[str, float]] = {}
    raw = {}
    for name, suffix in (("vdm", keys.NAV_VDM), ("giinav", keys.NAV_GIINAV)):
        lat = solution_latency_ms(col, suffix)
        raw[name] = lat
        out[f"latency_{name}"] = percentiles(lat[:, 1])
        steady = lat[lat[:, 0] >= lat[0, 0] + SETTLE_S * 1e9, 1] if len(lat) else lat[:, 1]
        out[f"latency_{name}_steady"] = percentiles(steady)
    np.savez(out_dir / "latency.npz", vdm=raw["vdm"], giinav=raw["giinav"])
    return out


def proc_usage(pid: int) -> dict[str, float]:
    """CPU seconds (utime+stime) and VmHWM / VmRSS [MB] of a live process."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    cpu = (int(fields[11]) + int(fields[12])) / CLK_TCK  # utime, stime (fields 14, 15)
    mem = status_mb(pid)
    return {"cpu_s": cpu, "hwm_mb": mem.get("VmHWM", 0.0), "rss_mb": mem.get("VmRSS", 0.0)}


def run_graph(
    flight: Path,
    speed: float,
    out_dir: Path,
    extra: dict[str, list[str]] | None = None,
    nice: int = 0,
) -> dict[str, Any]:
    """One replay through the graph; returns latencies, statuses, resource usage, wall time."""
    o = GraphOptions(flight, out_dir, speed, free_port(), extra=extra or {}, nice=nice)
    stop = threading.Event()
    usage: dict[str, dict[str, float]] = {}
    with Graph(o) as g:
        g.start(stop)
        assert g.session is not None
        col = NavCollector(g.session, o.vehicle)
        watch = InboxWatch(g.session, o.vehicle)
        t0 = time.monotonic()
        while g.procs["ingest"].poll() is None:
            time.sleep(0.05)
            col.drain()
        t_replay = time.monotonic() - t0
        drained = g.wait_replay(stop)
        t_drain = time.monotonic() - t0 - t_replay
        col.drain()
        peaks = watch.peaks()
        watch.close()
        status = {n: g.status(n) for n in g.procs if n not in ("router", "ingest")}
        for name, p in g.procs.items():
            if p.poll() is None:
                usage[name] = proc_usage(p.pid)
        codes = g.stop()
    col.drain()
    return {
        "speed": speed,
        "replay_wall_s": t_replay,
        "drained": drained,
        "lag_s": t_drain,
        "inbox_peak": peaks,
        "codes": codes,
        **latencies(col, out_dir),
        "status": {
            n: None if s is None else {"counters": s.counters, "metrics": s.metrics}
            for n, s in status.items()
        },  # fmt: skip
        "usage": usage,
        "n_vdm": len(col.final_vdm()),
    }


def dropped(res: dict[str, Any]) -> dict[str, int]:
    """The ``dropped`` counter of every service that reported a status (-1: no status)."""
    return {n: -1 if s is None else int(s["counters"].get("dropped", 0))
            for n, s in res["status"].items()}  # fmt: skip


def print_latency(res: dict[str, Any]) -> None:
    """Latency table."""
    vdm = res["status"].get("vdm") or {"counters": {}}
    c = vdm["counters"]
    print(f"graph at {res['speed']:g}x: IMU arrival -> solution of that stamp "
          f"(rollbacks {c.get('rollbacks', '?')}, late {c.get('late', '?')})")  # fmt: skip
    for name in ("vdm", "vdm_steady", "giinav", "giinav_steady"):
        p = res[f"latency_{name}"]
        print(f"  nav/{name:14s} n={p['n']:6d}  median {p['median_ms']:7.2f} ms  "
              f"p99 {p['p99_ms']:7.2f} ms  max {p['max_ms']:7.2f} ms")  # fmt: skip


def print_speed(res: dict[str, Any]) -> None:
    """One line of the speed sweep."""
    d = dropped(res)
    vdm = res["status"].get("vdm") or {"counters": {}, "metrics": {}}
    print(f"  {res['speed']:5g}x  {verdict(d, res['inbox_peak'])}  "
          f"replay {res['replay_wall_s']:6.1f} s  drained {res['drained']!s:5s} "
          f"{res['lag_s']:.1f} s after it  dropped {d}  inbox peak {res['inbox_peak']}  "
          f"vdm epochs {res['n_vdm']}  "
          f"rollbacks {vdm['counters'].get('rollbacks')}  "
          f"shed epochs {vdm['counters'].get('shed_epochs')}  "
          f"batch_max {vdm['metrics'].get('batch_max')}")  # fmt: skip


def print_usage(res: dict[str, Any], flight_s: float) -> None:
    """CPU and memory per process."""
    print(f"resources over {flight_s:.0f} s of flight at {res['speed']:g}x "
          f"(replay {res['replay_wall_s']:.0f} s wall):")  # fmt: skip
    for name, u in res["usage"].items():
        pc = 100 * u["cpu_s"] / res["replay_wall_s"]
        print(f"  {name:10s} cpu {u['cpu_s']:7.1f} s ({pc:5.1f} %)  "
              f"VmHWM {u['hwm_mb']:6.0f} MB  VmRSS {u['rss_mb']:6.0f} MB")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """``python -m services.bench {latency,speed,resources,soak} FLIGHT``."""
    p = argparse.ArgumentParser(prog="python -m services.bench")
    p.add_argument("what", choices=("latency", "speed", "resources", "soak"))
    p.add_argument("flight", type=Path)
    p.add_argument("--speed", type=float, default=1.0)
    p.add_argument("--speeds", default="5,8,10", help="speed sweep (comma-separated)")
    p.add_argument("--gnss-wait", type=float, default=None, help="VDM --gnss-wait [s]")
    p.add_argument("--out-dir", type=Path, default=None, help="graph logs (default: a temp dir)")
    p.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    p.add_argument("--nice", type=int, default=0, help="niceness of the onboard chain (up --nice)")
    add_soak_args(p)
    a = p.parse_args(argv)
    if a.what == "soak":
        return soak_main(a)
    if a.nice and a.what == "latency":
        os.setpriority(os.PRIO_PROCESS, 0, a.nice)  # the collector measures at the same priority
    extra = {} if a.gnss_wait is None else {"vdm": ["--gnss-wait", str(a.gnss_wait)]}
    speeds = [float(s) for s in a.speeds.split(",")] if a.what == "speed" else [a.speed]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for speed in speeds:
            out = (a.out_dir or Path(tmp)) / f"x{speed:g}"
            res = run_graph(a.flight, speed, out, extra, a.nice)
            results.append(res)
            if a.what == "latency":
                print_latency(res)
            elif a.what == "speed":
                print_speed(res)
            else:
                from shared.flightlog import read_flight

                print_usage(res, read_flight(a.flight).info.duration_s)
                print_latency(res)
            sys.stdout.flush()
    if a.json is not None:
        a.json.write_text(json.dumps(results, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
