"""``vdmnav up``: the whole service graph on this machine, on loopback.

Starts, as subprocesses, the onboard router (``tcp/127.0.0.1:<port>``), then the recorder,
GCS bridge (writing an ``.rrd``), time sync, GiiNav and the VDM estimator as peers of it; waits
for their liveliness tokens; then ingest replaying a flight or flying the live simulator
(``--sim SCENARIO``) at ``--speed``. While it runs, a child that dies is restarted with
back-off, and one that keeps dying fails ``up`` (``services.supervise``; ingest, whose end is the
replay's, is not restarted: a non-zero exit of it fails ``up``). ``--no-record`` starts no
recorder. Ctrl-C / SIGTERM
stops everything (SIGTERM to each, in reverse start order, router last). With
``--exit-after-replay`` it stops by itself once the replay is over and the estimators have
drained their inboxes.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh

from services.supervise import GiveUp, RestartBook, RestartPolicy
from shared import keys
from shared.messages import Status, decode
from shared.zenoh_session import ZenohSettings

log = logging.getLogger(__name__)
REPO = Path(__file__).resolve().parents[1]
#: services started before ingest (their liveliness tokens are awaited)
PEERS = ("recorder", "gcs_bridge", "time_sync", "giinav", "vdm")
ESTIMATORS = ("giinav", "vdm")
#: the onboard chain a sample crosses on its way to a solution (``GraphOptions.nice``; the
#: systemd units give the same processes ``Nice=-10``)
PRIORITY = ("router", "ingest", "time_sync", "giinav", "vdm")
#: services whose inbox ``wait_replay`` waits to be drained
DRAINED = ("giinav", "vdm", "gcs_bridge")  # (the recorder counts status samples: never idle)


@dataclass
class GraphOptions:
    """What ``up`` starts. ``cc``: ``sync`` (ingest sends raw commands, time sync re-tags them)
    or ``log`` (ingest replays the log's GPS-time commands; no time-sync process)."""

    flight: Path | None  # flight log ingest replays (None: the live simulator, ``sim``)
    out_dir: Path
    speed: float = 1.0
    port: int = 7447
    vehicle: str = keys.DEFAULT_VEHICLE
    platform: str = "tp2"
    cc: str = "sync"
    giinav_every: int = 2
    extra: dict[str, list[str]] = field(default_factory=dict)
    nice: int = 0  # niceness of the onboard real-time chain (PRIORITY); < 0 needs CAP_SYS_NICE
    sim: str | None = None  # live-simulator scenario ingest flies instead of a replay
    seed: int = 0  # its seed
    duration_s: float | None = None  # its duration [s] (None: the scenario's)
    recorder: bool = True  # start the recorder (``--no-record``: not)
    restart: RestartPolicy = field(default_factory=RestartPolicy)

    def __post_init__(self) -> None:
        if (self.flight is None) == (self.sim is None):
            raise ValueError("up: give a flight log to replay or a --sim scenario (one of them)")

    def source_args(self) -> list[str]:
        """Ingest's source options: ``--replay FLIGHT`` or ``--sim SCENARIO --seed N``."""
        if self.sim is None:
            return ["--replay", str(self.flight)]
        dur = [] if self.duration_s is None else ["--duration", f"{self.duration_s:g}"]
        return ["--sim", self.sim, "--seed", str(self.seed), *dur]

    @property
    def endpoint(self) -> str:
        """The router's loopback endpoint."""
        return f"tcp/127.0.0.1:{self.port}"

    @property
    def rrd(self) -> Path:
        """The GCS bridge's rerun recording."""
        return self.out_dir / "graph.rrd"

    @property
    def record(self) -> Path:
        """The recorder's flight log."""
        return self.out_dir / "graph_record.mcap"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def commands(o: GraphOptions) -> list[tuple[str, list[str]]]:
    """(name, argv) of every process in start order (router first, ingest last)."""
    py, ep, veh = sys.executable, o.endpoint, ["--vehicle", o.vehicle]

    def svc(name: str, *args: str) -> tuple[str, list[str]]:
        argv = [py, "-m", f"services.{name}", "--connect", ep, *veh, *args]
        return name, argv + o.extra.get(name, [])

    out = [("router", [py, "-m", "services.router", "--listen", ep])]
    if o.recorder:
        out.append(svc("recorder", "-o", str(o.record)))
    out.append(svc("gcs_bridge", "--rrd", str(o.rrd)))
    if o.cc == "sync":
        out.append(svc("time_sync"))
    out.append(svc("giinav", "--platform", o.platform, "--publish-every", str(o.giinav_every)))
    out.append(svc("vdm", "--platform", o.platform))
    cc = "off" if o.cc == "sync" else "log"
    out.append(svc("ingest", *o.source_args(), "--speed", str(o.speed), "--cc", cc,
                   "--wait-subscribers", "30"))  # fmt: skip
    return out


class Graph:
    """The running processes of one ``up`` (a context manager: stops everything on exit)."""

    def __init__(self, options: GraphOptions) -> None:
        self.o = options
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.codes: dict[str, int] = {}
        self.session: zenoh.Session | None = None
        self.book = RestartBook(options.restart)
        self.failure: str | None = None  # why the supervisor gave up (``up`` then fails)
        self._argv: dict[str, list[str]] = {}
        self._env: dict[str, str] = {}
        self._lock = threading.Lock()  # procs, against the supervisor thread
        self._stopping = threading.Event()
        self._stop: threading.Event | None = None
        self._supervisor: threading.Thread | None = None

    def start(self, stop: threading.Event | None = None, timeout_s: float = 60.0) -> None:
        """Start the router and peers, wait for their tokens, then start ingest."""
        self.o.out_dir.mkdir(parents=True, exist_ok=True)
        self._stop = stop
        cmds = commands(self.o)
        env = self._env = dict(os.environ, PYTHONPATH=str(REPO))
        for name, argv in cmds[:-1]:
            self._spawn(name, argv, env)
            if name == "router":
                time.sleep(0.3)
        settings = ZenohSettings(mode="peer", listen=("tcp/127.0.0.1:0",),
                                 connect=(self.o.endpoint,))  # fmt: skip
        self.session = zenoh.open(settings.to_config())
        want = {n for n, _ in cmds[1:-1]}
        end = time.monotonic() + timeout_s
        while (missing := want - self.alive()) and time.monotonic() < end:
            if stop is not None and stop.is_set():
                return
            self._check_running()
            time.sleep(0.2)
        if missing:
            raise RuntimeError(f"up: services not alive after {timeout_s:.0f} s: {sorted(missing)}")
        self._spawn(*cmds[-1], env)
        self.supervise()

    def supervise(self) -> None:
        """Start the supervisor thread (restarts, give-up: :meth:`_supervise`)."""
        self._supervisor = threading.Thread(target=self._supervise, name="up-supervisor",
                                            daemon=True)  # fmt: skip
        self._supervisor.start()

    def _spawn(self, name: str, argv: list[str], env: dict[str, str], mode: str = "wb") -> None:
        logf = open(self.o.out_dir / f"{name}.log", mode)  # noqa: SIM115 (kept for the process)
        nice = self.o.nice if name in PRIORITY else 0
        self._argv[name] = argv
        self.procs[name] = subprocess.Popen(
            argv, cwd=REPO, env=env, stdout=logf, stderr=logf,
            preexec_fn=(lambda: os.setpriority(os.PRIO_PROCESS, 0, nice)) if nice else None,
        )  # fmt: skip
        logf.close()  # the child has its own descriptor
        self.book.started(name, time.monotonic())
        log.info("started %s (pid %d)", name, self.procs[name].pid)

    def _supervise(self, period_s: float = 0.2) -> None:
        """Restart a child that died (after its back-off); give up on one that keeps dying
        (``failure`` set, the stop event set: ``up`` then stops everything and fails). Ingest
        is not restarted (a replay would start over): a non-zero exit of it is a failure."""
        due: dict[str, float] = {}  # restart time of the dead children
        while not self._stopping.wait(period_s):
            now = time.monotonic()
            with self._lock:
                if self._stopping.is_set():
                    return
                for name, p in self.procs.items():
                    code = p.poll()
                    if code is None or name in due or (name == "ingest" and code == 0):
                        continue
                    where = self.o.out_dir / f"{name}.log"
                    if name == "ingest":
                        self._give_up(f"ingest exited with code {code} (see {where})")
                        return
                    try:
                        delay = self.book.died(name, code, now)
                    except GiveUp as exc:
                        self._give_up(f"{exc} (see {where})")
                        return
                    log.warning("%s (pid %d) died with exit code %d; restarting it in %.1f s "
                                "(restart #%d; see %s)", name, p.pid, code, delay,
                                self.book.restarts[name], where)  # fmt: skip
                    due[name] = now + delay
                for name in [n for n, t in due.items() if t <= now]:
                    del due[name]
                    self._spawn(name, self._argv[name], self._env, mode="ab")

    def _give_up(self, why: str) -> None:
        self.failure = f"up: {why}"
        log.error("%s", self.failure)
        if self._stop is not None:
            self._stop.set()

    def _check_running(self) -> None:
        for name, p in self.procs.items():
            if p.poll() is not None and name != "ingest":
                raise RuntimeError(f"up: {name} exited with {p.returncode} "
                                   f"(see {self.o.out_dir / (name + '.log')})")  # fmt: skip

    def alive(self) -> set[str]:
        """Names of the services whose liveliness token is present."""
        assert self.session is not None
        out = set()
        for r in self.session.liveliness().get(keys.key("alive/*", self.o.vehicle), timeout=1):
            if r.ok is not None:
                out.add(str(r.ok.key_expr).rsplit("/", 1)[-1])
        return out

    def status(self, name: str) -> Status | None:
        """The latest status of a service (its queryable), or None."""
        assert self.session is not None
        for r in self.session.get(keys.status_key(name, self.o.vehicle), timeout=2):
            if r.ok is not None:
                msg = decode(r.ok.payload.to_bytes())
                return msg if isinstance(msg, Status) else None
        return None

    def wait_replay(self, stop: threading.Event | None = None, timeout_s: float = 600) -> bool:
        """Wait for ingest to finish its replay, then for the estimators and the GCS bridge to
        drain their inbox."""
        p = self.procs["ingest"]
        end = time.monotonic() + timeout_s
        while p.poll() is None and time.monotonic() < end and self.failure is None:
            if stop is not None and stop.is_set():
                return False
            time.sleep(0.2)
        last: dict[str, int] = {}
        idle = 0
        while idle < 3 and time.monotonic() < end and not (stop is not None and stop.is_set()):
            time.sleep(0.5)
            now = {}
            for n in DRAINED:
                if n not in self.procs:
                    continue
                st = self.status(n)
                busy = st is None or st.metrics.get("inbox", 1) or st.metrics.get("pending", 0)
                now[n] = -1 if st is None or busy else st.counters["received"]
            idle = idle + 1 if now == last and -1 not in now.values() else 0
            last = now
        return idle >= 3 and self.failure is None

    def dropped(self) -> dict[str, int]:
        """The ``dropped`` counter (inbox overflow) of every running service (-1: no status)."""
        out = {}
        for name in self.procs:
            if name != "router" and self.procs[name].poll() is None:
                st = self.status(name)
                out[name] = -1 if st is None else int(st.counters.get("dropped", 0))
        return out

    def stop(self, timeout_s: float = 10.0) -> dict[str, int]:
        """SIGTERM every process in reverse start order; returns their exit codes."""
        self._stopping.set()
        if self._supervisor is not None and self._supervisor is not threading.current_thread():
            self._supervisor.join()
        if self.session is not None:
            self.session.close()
            self.session = None
        for name in reversed(list(self.procs)):
            p = self.procs[name]
            if name in self.codes:
                continue  # stopped already
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
            try:
                self.codes[name] = p.wait(timeout_s)
            except subprocess.TimeoutExpired:
                p.kill()
                self.codes[name] = -9
        return dict(self.codes)

    def __enter__(self) -> Graph:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def add_parser(subparsers: Any) -> None:
    """``vdmnav up``."""
    p = subparsers.add_parser("up", help="start the whole service graph on loopback")
    p.add_argument("flight", type=Path, nargs="?", help="flight log (.mcap) for ingest to replay")
    p.add_argument("--sim", metavar="SCENARIO", help="fly the live simulator instead (e.g. rtf15)")
    p.add_argument("--seed", type=int, default=0, help="live simulator seed (default 0)")
    p.add_argument("--duration", type=float, help="live simulator duration [s] (the scenario's)")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed (default 1)")
    p.add_argument("-o", "--out-dir", type=Path, default=Path("up_out"), help="outputs, logs")
    p.add_argument("--port", type=int, default=7447, help="router port on 127.0.0.1")
    p.add_argument("--platform", help="platform config (default: the --sim scenario's, else tp2)")
    p.add_argument("--vehicle", default=keys.DEFAULT_VEHICLE, help="vehicle id")
    p.add_argument("--cc", choices=("sync", "log"), default="sync",
                   help="commands re-tagged by time sync (sync) or the log's (log)")  # fmt: skip
    p.add_argument("--exit-after-replay", action="store_true", help="stop when the replay ends")
    p.add_argument("--nice", type=int, default=0,
                   help="niceness of router, ingest, time sync, GiiNav, VDM (e.g. -10; < 0 needs "
                        "root or CAP_SYS_NICE)")  # fmt: skip
    p.add_argument("--no-record", action="store_true", help="run without the recorder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav up``: run until Ctrl-C/SIGTERM (or the replay's end)."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s up %(levelname)s %(message)s")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        o = GraphOptions(args.flight, args.out_dir, args.speed, args.port, args.vehicle,
                         args.platform or _default_platform(args.sim), args.cc, nice=args.nice,
                         sim=args.sim, seed=args.seed, duration_s=args.duration,
                         recorder=not args.no_record)  # fmt: skip
    except (ValueError, KeyError) as exc:
        print(f"vdmnav up: {exc}", file=sys.stderr)
        return 2
    with Graph(o) as g:
        g.start(stop)
        print(f"up: graph on {o.endpoint}; logs in {o.out_dir}; Ctrl-C stops")
        if args.exit_after_replay:
            g.wait_replay(stop)
        else:
            stop.wait()
        codes = g.stop()
    print("up: stopped " + ", ".join(f"{n}={c}" for n, c in codes.items()))
    if g.failure is not None:
        print(g.failure, file=sys.stderr)
        return 1
    return 0 if all(c == 0 for c in codes.values()) else 1


def _default_platform(sim: str | None) -> str:
    """The platform config of a live-simulator scenario (tp2 without one)."""
    if sim is None:
        return "tp2"
    from vdm_estimator.sim.scenarios import get_scenario

    return get_scenario(sim).platform


def main() -> int:
    """``python -m services.up``."""
    p = argparse.ArgumentParser(prog="python -m services.up")
    sub = p.add_subparsers()
    add_parser(sub)
    return int(run(p.parse_args(["up", *sys.argv[1:]])))


if __name__ == "__main__":
    sys.exit(main())
