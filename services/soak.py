"""Soak benchmark of the service graph (issue 15 sec. 6): ``python -m services.bench soak``.

While the graph (``services.up``) replays a flight, the VmRSS (``/proc/<pid>/status``) of every
process is sampled every ``--rss-every`` seconds of wall time, and every service's status
sample (published each second) is watched for its ``inbox`` length. Reported per process: the
RSS at the first sample after ``--warmup`` seconds (the hand-over and numba compilation are
left out), the RSS at the last sample, and the least-squares slope [MB/min] over the samples
after the warm-up; per service the inbox peak and the ``dropped`` counter after the replay.
``--limit S`` stops after S wall seconds (a fast replay of a long flight); ``--json FILE``
writes the whole series.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from services.up import Graph, GraphOptions, free_port
from shared import keys
from shared.messages import Status, decode

DEFAULT_EVERY_S = 30.0
DEFAULT_WARMUP_S = 120.0
DRAIN_TIMEOUT_S = 120.0  # after the replay, the estimators' catch-up (else: "drained False")


def status_mb(pid: int) -> dict[str, float]:
    """The memory lines (``Vm*``, e.g. VmRSS, VmHWM) of ``/proc/<pid>/status`` [MB]; empty when
    the process is gone (a zombie has none either)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return {}
    out: dict[str, float] = {}
    for line in text.splitlines():
        name, _, value = line.partition(":")
        if name.startswith("Vm"):
            out[name] = int(value.split()[0]) / 1024.0
    return out


def vm_rss_mb(pid: int) -> float:
    """VmRSS [MB] of a live process (NaN when it is gone)."""
    return status_mb(pid).get("VmRSS", math.nan)


def slope_mb_per_min(t_s: np.ndarray, rss_mb: np.ndarray) -> float:
    """Least-squares slope of RSS [MB] over time [s], in MB/min, of the finite samples (NaN
    with fewer than two)."""
    ok = np.isfinite(rss_mb)
    if ok.sum() < 2 or np.ptp(t_s[ok]) <= 0:
        return math.nan
    return float(np.polyfit(t_s[ok], rss_mb[ok], 1)[0] * 60.0)


@dataclass
class RssSeries:
    """RSS samples [MB] of named processes at common times [s since the start]."""

    t_s: list[float] = field(default_factory=list)
    rss_mb: dict[str, list[float]] = field(default_factory=dict)

    def sample(self, t_s: float, pids: dict[str, int | None]) -> None:
        """One sample of every process (NaN for one not running); a process first seen now
        gets NaN for the earlier samples, one no longer named gets NaN from now on."""
        for name in pids:
            self.rss_mb.setdefault(name, [math.nan] * len(self.t_s))
        self.t_s.append(t_s)
        for name, col in self.rss_mb.items():
            pid = pids.get(name)
            col.append(math.nan if pid is None else vm_rss_mb(pid))

    def summary(self, warmup_s: float) -> dict[str, dict[str, float]]:
        """Per process: RSS at the first and last finite sample after ``warmup_s``, the slope
        [MB/min] over those samples and their number."""
        t = np.asarray(self.t_s, dtype=np.float64)
        out = {}
        for name, col in self.rss_mb.items():
            r = np.asarray(col, dtype=np.float64)
            keep = (t >= warmup_s) & np.isfinite(r)
            kept = r[keep]
            out[name] = {
                "start_mb": float(kept[0]) if kept.size else math.nan,
                "end_mb": float(kept[-1]) if kept.size else math.nan,
                "slope_mb_min": slope_mb_per_min(t[keep], kept),
                "n": int(kept.size),
            }
        return out


class InboxWatch:
    """The largest ``inbox`` metric in every service's status samples (a subscriber)."""

    def __init__(self, session: zenoh.Session, vehicle: str) -> None:
        self.peak: dict[str, int] = {}
        self._lock = threading.Lock()
        self._sub = session.declare_subscriber(keys.status_key("*", vehicle), self._on_status)

    def _on_status(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes())
        if isinstance(msg, Status):
            with self._lock:
                n = int(msg.metrics.get("inbox", 0))
                self.peak[msg.source] = max(self.peak.get(msg.source, 0), n)

    def peaks(self) -> dict[str, int]:
        """A copy of the peaks so far."""
        with self._lock:
            return dict(self.peak)

    def close(self) -> None:
        """Undeclare the subscriber."""
        self._sub.undeclare()


def live_pids(g: Graph) -> dict[str, int | None]:
    """pid of every child of the graph, None for one that has exited."""
    return {n: (p.pid if p.poll() is None else None) for n, p in g.procs.items()}


def sample_until(
    g: Graph, series: RssSeries, every_s: float, limit_s: float | None, stop: threading.Event
) -> float:
    """Sample ``series`` at 0, ``every_s``, 2 ``every_s``, ... until ingest exits, ``limit_s``
    wall seconds passed or ``stop``, and once more then; returns the wall time sampled [s]."""
    t0 = time.monotonic()
    series.sample(0.0, live_pids(g))
    k = 1
    while g.procs["ingest"].poll() is None and not stop.is_set():
        now = time.monotonic() - t0
        if limit_s is not None and now >= limit_s:
            break
        if now >= k * every_s:
            series.sample(now, live_pids(g))
            k += 1
        else:
            stop.wait(min(k * every_s - now, 0.5))  # ingest's end is seen within 0.5 s
    wall = time.monotonic() - t0
    series.sample(wall, live_pids(g))
    return wall


def run_soak(
    flight: Path,
    speed: float,
    out_dir: Path,
    every_s: float = DEFAULT_EVERY_S,
    warmup_s: float = DEFAULT_WARMUP_S,
    limit_s: float | None = None,
    nice: int = 0,
) -> dict[str, Any]:
    """One soak replay; returns the series, its summary, inbox peaks and dropped counters."""
    o = GraphOptions(flight, out_dir, speed, free_port(), nice=nice)
    stop = threading.Event()
    series = RssSeries()
    with Graph(o) as g:
        g.start(stop)
        assert g.session is not None
        watch = InboxWatch(g.session, o.vehicle)
        wall = sample_until(g, series, every_s, limit_s, stop)
        finished = g.procs["ingest"].poll() is not None
        drained = g.wait_replay(stop, DRAIN_TIMEOUT_S) if finished else False
        dropped = g.dropped()
        watch.close()
        codes = g.stop()
    return {
        "speed": speed, "every_s": every_s, "warmup_s": warmup_s, "wall_s": wall,
        "replay_finished": finished, "drained": drained, "codes": codes,
        "summary": series.summary(warmup_s), "inbox_peak": watch.peaks(), "dropped": dropped,
        "t_s": series.t_s, "rss_mb": series.rss_mb,
    }  # fmt: skip


def print_soak(res: dict[str, Any]) -> None:
    """Per-process RSS table, then inbox peaks and drops."""
    print(f"soak at {res['speed']:g}x over {res['wall_s']:.0f} s wall (RSS every "
          f"{res['every_s']:g} s, after a {res['warmup_s']:g} s warm-up; replay finished "
          f"{res['replay_finished']}, drained {res['drained']}):")  # fmt: skip
    for name, s in res["summary"].items():
        print(f"  {name:10s} RSS {s['start_mb']:7.1f} -> {s['end_mb']:7.1f} MB  "
              f"slope {s['slope_mb_min']:+7.3f} MB/min  (n={s['n']})")  # fmt: skip
    print(f"  inbox peak {res['inbox_peak']}")
    print(f"  dropped {res['dropped']}")


def add_soak_args(p: argparse.ArgumentParser) -> None:
    """The ``soak`` options of ``python -m services.bench``."""
    p.add_argument("--rss-every", type=float, default=DEFAULT_EVERY_S,
                   help="soak: RSS sampling period [s wall]")  # fmt: skip
    p.add_argument("--warmup", type=float, default=DEFAULT_WARMUP_S,
                   help="soak: seconds left out of the slope (hand-over, compilation)")  # fmt: skip
    p.add_argument("--limit", type=float, default=None,
                   help="soak: stop after this many wall seconds")  # fmt: skip


def soak_main(a: argparse.Namespace) -> int:
    """``python -m services.bench soak FLIGHT``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = (a.out_dir or Path(tmp)) / f"soak_x{a.speed:g}"
        res = run_soak(a.flight, a.speed, out, a.rss_every, a.warmup, a.limit, a.nice)
    print_soak(res)
    if a.json is not None:
        a.json.write_text(json.dumps(res, indent=1, default=str))
    return 0
