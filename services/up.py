"""``vdmnav up``: the whole service graph on this machine, on loopback.

Starts, as subprocesses, the onboard router, then the recorder, GCS bridge (writing an ``.rrd``;
with ``--rerun-serve [HOST:]PORT`` also serving the live view there: the address is checked and
the viewer command printed first), time sync, GiiNav and the VDM estimator connected to it;
waits for their liveliness tokens; then ingest replaying a flight or flying the live simulator
(``--sim SCENARIO``) at ``--speed``, or reading a real autopilot over MAVLink (``--mavlink
ENDPOINT``, until stopped; with ``--gps-input coasting|always`` the VDM solution goes back to
it as ``GPS_INPUT``, at most ``--gps-input-rate`` a second). While it runs, a child that dies
is restarted with back-off, and one that keeps dying fails ``up`` (``services.supervise``;
ingest, whose end is the replay's, is not restarted: a non-zero exit of it fails ``up``).
``--no-record`` starts no recorder. Ctrl-C / SIGTERM stops everything (SIGTERM to each, in
reverse start order, router last). With ``--exit-after-replay`` it stops by itself once the
replay is over and the estimators have drained their inboxes.

Security as deployed (default): the router runs ``deploy/zenoh/onboard-router.json5`` (mutual
TLS, access control by certificate name) with its onboard listener on ``tls/127.0.0.1:<port>``
and its ground listener on a second loopback port; every service is a Zenoh client of it with
its own certificate (``--tls DIR --identity NAME``; the GCS bridge and ``up``'s own session are
the ground station, on the ground listener), so every sample crosses the router's access
control. Certificates come from ``--certs DIR`` (made there by ``vdmnav certs`` if missing;
default ``OUT_DIR/certs``). ``--no-tls``: plain TCP on loopback, services as peers (as before).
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

from services.gcs_bridge.serve_address import ServeAddress, add_rerun_serve, announce
from services.ingest.gps_input import DEFAULT_RATE_HZ, WHEN
from services.supervise import GiveUp, RestartBook, RestartPolicy
from shared import keys
from shared.messages import Status, decode
from shared.zenoh_session import ZenohSettings

log = logging.getLogger(__name__)
REPO = Path(__file__).resolve().parents[1]
#: services started before ingest (their liveliness tokens are awaited)
PEERS = ("recorder", "gcs_bridge", "time_sync", "giinav", "vdm")
GROUND = "ground"  # the identity of the ground station (the GCS bridge, up's own session)
ESTIMATORS = ("giinav", "vdm")
#: the onboard chain a sample crosses on its way to a solution (``GraphOptions.nice``; the
#: systemd units give the same processes ``Nice=-10``)
PRIORITY = ("router", "ingest", "time_sync", "giinav", "vdm")
DEPLOYED_NICE = -10  # the units' Nice= of the PRIORITY chain
#: services whose inbox ``wait_replay`` waits to be drained
DRAINED = ("giinav", "vdm", "gcs_bridge")  # (the recorder counts status samples: never idle)


@dataclass
class GraphOptions:
    """What ``up`` starts. ``cc``: ``sync`` (ingest sends raw commands, time sync re-tags them)
    or ``log`` (ingest replays the log's GPS-time commands; no time-sync process)."""

    flight: Path | None  # flight log ingest replays (None: ``sim`` or ``mavlink``)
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
    tls: bool = True  # mutual TLS + the deployed access control (module docstring)
    certs: Path | None = None  # certificate directory (None: out_dir / "certs")
    ground_port: int = 0  # the router's ground-link port (0: a free one)
    recorder: bool = True  # start the recorder (``--no-record``: not)
    rerun_serve: ServeAddress | None = None  # where the GCS bridge serves the live view
    restart: RestartPolicy = field(default_factory=RestartPolicy)
    mavlink: str | None = None  # pymavlink URL ingest reads the autopilot on (a live source)
    gps_input: str | None = None  # with mavlink: the VDM solution to it (``WHEN``; None: never)
    gps_input_rate: float | None = None  # its messages a second at most (None: ingest's, 5)

    def __post_init__(self) -> None:
        self._check_source()
        self._check_gps_input()
        if self.tls and self.ground_port == 0:
            self.ground_port = free_port()
        if self.certs is None:
            self.certs = self.out_dir / "certs"

    def _check_source(self) -> None:
        """Exactly one source: FLIGHT, ``sim`` or ``mavlink`` (ValueError naming them)."""
        given = [n for n, v in (("FLIGHT", self.flight), ("--sim", self.sim),
                                ("--mavlink", self.mavlink)) if v is not None]  # fmt: skip
        what = "a flight log to replay, a --sim scenario or --mavlink ENDPOINT"
        if not given:
            raise ValueError(f"up: give {what}")
        if len(given) > 1:
            raise ValueError(f"up: give one of {what}, not {' and '.join(given)}")
        if self.mavlink is not None and self.cc == "log":
            raise ValueError("up: --cc log needs a flight log (the MAVLink source sends raw "
                             "commands, re-tagged by time sync: --cc sync)")  # fmt: skip

    def _check_gps_input(self) -> None:
        """``gps_input`` and its rate only with ``mavlink``, the rate only with ``gps_input``."""
        for opt, v in (("--gps-input", self.gps_input), ("--gps-input-rate", self.gps_input_rate)):
            if v is not None and self.mavlink is None:
                raise ValueError(f"up: {opt} needs the MAVLink source (--mavlink ENDPOINT)")
        if self.gps_input_rate is not None and self.gps_input is None:
            raise ValueError("up: --gps-input-rate needs --gps-input coasting|always")
        if self.gps_input is not None and self.gps_input not in WHEN:
            raise ValueError(f"up: --gps-input must be one of {', '.join(WHEN)}")
        if self.gps_input_rate is not None and not self.gps_input_rate > 0:
            raise ValueError(f"up: --gps-input-rate must be > 0, got {self.gps_input_rate:g}")

    def source_args(self) -> list[str]:
        """Ingest's source options: ``--replay FLIGHT``, ``--sim SCENARIO --seed N`` or
        ``--mavlink ENDPOINT`` (and the ``--gps-input`` options)."""
        if self.mavlink is not None:
            return ["--mavlink", self.mavlink, *self.gps_input_args()]
        if self.sim is None:
            return ["--replay", str(self.flight)]
        dur = [] if self.duration_s is None else ["--duration", f"{self.duration_s:g}"]
        return ["--sim", self.sim, "--seed", str(self.seed), *dur]

    def gps_input_args(self) -> list[str]:
        """Ingest's ``--gps-input WHEN [--gps-input-rate HZ]`` (none without ``gps_input``)."""
        if self.gps_input is None:
            return []
        rate = self.gps_input_rate
        rated = [] if rate is None else ["--gps-input-rate", f"{rate:g}"]
        return ["--gps-input", self.gps_input, *rated]

    @property
    def endpoint(self) -> str:
        """The router's onboard endpoint (loopback)."""
        return f"tls/localhost:{self.port}" if self.tls else f"tcp/127.0.0.1:{self.port}"

    @property
    def ground_endpoint(self) -> str:
        """Where the ground station connects (the onboard endpoint without TLS)."""
        return f"tls/localhost:{self.ground_port}" if self.tls else self.endpoint

    def zenoh_args(self, identity: str) -> list[str]:
        """A service's Zenoh arguments: ``--connect`` and, with TLS, client + certificate."""
        ep = self.ground_endpoint if identity == GROUND else self.endpoint
        if not self.tls:
            return ["--connect", ep]
        return ["--connect", ep, "--mode", "client", "--tls", str(self.certs),
                "--identity", identity]  # fmt: skip

    def session_settings(self, identity: str = GROUND) -> ZenohSettings:
        """``up``'s own session (the ground station's identity with TLS), or a session with
        another identity of the certificate directory (fault tests: a holder of ingest's
        certificate may put sensor samples)."""
        if not self.tls:
            return ZenohSettings(mode="peer", listen=("tcp/127.0.0.1:0",), connect=(self.endpoint,))
        ep = self.ground_endpoint if identity == GROUND else self.endpoint
        return ZenohSettings(mode="client", connect=(ep,), tls_dir=str(self.certs),
                             identity=identity)  # fmt: skip

    def ensure_certs(self) -> None:
        """Make the certificates (``vdmnav certs``) unless the directory has them all."""
        from shared.certs import IDENTITIES, make_all

        d = self.certs
        assert d is not None
        if self.tls and not all((d / f"{n}.pem").is_file() for n in (*IDENTITIES, "ca")):
            make_all(d)

    @property
    def rrd(self) -> Path:
        """The GCS bridge's rerun recording."""
        return self.out_dir / "graph.rrd"

    @property
    def record(self) -> Path:
        """The recorder's flight log."""
        return self.out_dir / "graph_record.mcap"


def deployed_nice() -> int:
    """The chain's niceness as the systemd units run it (``Nice=-10``) when this process may
    raise a priority (root or CAP_SYS_NICE), else 0 (it then runs at the default priority)."""
    cur = os.getpriority(os.PRIO_PROCESS, 0)
    try:
        os.setpriority(os.PRIO_PROCESS, 0, cur - 1)
    except PermissionError:
        return 0
    os.setpriority(os.PRIO_PROCESS, 0, cur)
    return DEPLOYED_NICE


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def commands(o: GraphOptions) -> list[tuple[str, list[str]]]:
    """(name, argv) of every process in start order (router first, ingest last)."""
    from services.router import secure_args

    py, veh = sys.executable, ["--vehicle", o.vehicle]

    def svc(name: str, *args: str) -> tuple[str, list[str]]:
        ident = GROUND if name == "gcs_bridge" else name
        argv = [py, "-m", f"services.{name}", *o.zenoh_args(ident), *veh, *args]
        return name, argv + o.extra.get(name, [])

    if o.tls:
        assert o.certs is not None
        router = secure_args(o.certs, [f"tls/127.0.0.1:{o.port}", f"tls/127.0.0.1:{o.ground_port}"])
    else:
        router = ["--listen", o.endpoint]
    out = [("router", [py, "-m", "services.router", *router, *veh])]
    if o.recorder:
        out.append(svc("recorder", "-o", str(o.record)))
    serve = [] if o.rerun_serve is None else ["--serve", str(o.rerun_serve)]
    out.append(svc("gcs_bridge", "--rrd", str(o.rrd), *serve))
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
        self.o.ensure_certs()
        cmds = commands(self.o)
        self._stop = stop
        env = self._env = dict(os.environ, PYTHONPATH=str(REPO))
        self._spawn(*cmds[0], env)
        if not self.o.tls:
            time.sleep(0.3)  # peers open without the router; give it time to listen
        self.session = self._open_when_router_up(timeout_s)  # clients need the router up
        for name, argv in cmds[1:-1]:
            self._spawn(name, argv, env)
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

    def _open_when_router_up(self, timeout_s: float) -> zenoh.Session:
        conf = self.o.session_settings()
        end = time.monotonic() + timeout_s
        while True:
            try:
                return zenoh.open(conf.to_config())
            except zenoh.ZError:
                self._check_running()
                if time.monotonic() > end:
                    raise RuntimeError(f"up: router not reachable at {self.o.ground_endpoint} "
                                       f"after {timeout_s:.0f} s") from None  # fmt: skip
                time.sleep(0.1)

    def supervise(self) -> None:
        """Start the supervisor thread (restarts, give-up: :meth:`_supervise`)."""
        self._supervisor = threading.Thread(target=self._supervise, name="up-supervisor",
                                            daemon=True)  # fmt: skip
        self._supervisor.start()

    def _spawn(self, name: str, argv: list[str], env: dict[str, str], mode: str = "wb") -> None:
        logf = open(self.o.out_dir / f"{name}.log", mode)  # noqa: SIM115 (kept for the process)
        # with a niceness given, every child's is set: the chain's to it, the others' to the
        # default (>= 0), so a parent run at the chain's priority does not lift the recorder
        # and the GCS bridge with it (they inherited -10 from `bench --nice -10`)
        base = max(0, os.getpriority(os.PRIO_PROCESS, 0))
        nice = (self.o.nice if name in PRIORITY else base) if self.o.nice else None
        self._argv[name] = argv
        self.procs[name] = subprocess.Popen(
            argv, cwd=REPO, env=env, stdout=logf, stderr=logf,
            preexec_fn=(lambda: os.setpriority(os.PRIO_PROCESS, 0, nice)) if nice is not None
            else None,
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
    _add_source_args(p)
    p.add_argument("-o", "--out-dir", type=Path, default=Path("up_out"), help="outputs, logs")
    p.add_argument("--port", type=int, default=7447, help="router port on 127.0.0.1")
    p.add_argument("--platform", help="platform config (default: the --sim scenario's, else tp2)")
    p.add_argument("--vehicle", default=keys.DEFAULT_VEHICLE, help="vehicle id")
    p.add_argument("--cc", choices=("sync", "log"), default="sync",
                   help="commands re-tagged by time sync (sync) or the log's (log)")  # fmt: skip
    p.add_argument("--exit-after-replay", action="store_true",
                   help="stop when the replay ends (not with --mavlink)")  # fmt: skip
    p.add_argument("--nice", type=int, default=0,
                   help="niceness of router, ingest, time sync, GiiNav, VDM (e.g. -10; < 0 needs "
                        "root or CAP_SYS_NICE)")  # fmt: skip
    p.add_argument("--no-tls", action="store_true",
                   help="plain TCP on loopback, no access control (services as peers)")  # fmt: skip
    p.add_argument("--certs", type=Path,
                   help="certificate directory (vdmnav certs; default OUT_DIR/certs)")  # fmt: skip
    p.add_argument("--no-record", action="store_true", help="run without the recorder")
    p.add_argument("--qgc", metavar="URL",
                   help="the GCS bridge also speaks MAVLink to QGroundControl at URL "
                        "(pymavlink URL, e.g. udpout:127.0.0.1:14550)")  # fmt: skip
    add_rerun_serve(p)
    p.set_defaults(func=run)


def _add_source_args(p: argparse.ArgumentParser) -> None:
    """What ingest is fed by: FLIGHT, ``--sim`` or ``--mavlink`` (one of them), and its options."""
    p.add_argument("flight", type=Path, nargs="?", help="flight log (.mcap) for ingest to replay")
    p.add_argument("--sim", metavar="SCENARIO", help="fly the live simulator instead (e.g. rtf15)")
    p.add_argument("--seed", type=int, default=0, help="live simulator seed (default 0)")
    p.add_argument("--duration", type=float, help="live simulator duration [s] (the scenario's)")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed (default 1)")
    p.add_argument("--mavlink", metavar="ENDPOINT",
                   help="read a real autopilot over MAVLink instead (pymavlink URL, e.g. "
                        "udpin:0.0.0.0:14550); runs until stopped")  # fmt: skip
    p.add_argument("--gps-input", choices=WHEN,
                   help="--mavlink: send the VDM solution to the autopilot as GPS_INPUT while "
                        "the VDM is coasting, or always (default: never)")  # fmt: skip
    p.add_argument("--gps-input-rate", type=float, metavar="HZ",
                   help=f"--gps-input: at most HZ messages a second "
                        f"(default {DEFAULT_RATE_HZ:g})")  # fmt: skip


def graph_options(args: argparse.Namespace) -> GraphOptions:
    """The parsed ``vdmnav up`` arguments as :class:`GraphOptions` (ValueError, KeyError for an
    unknown scenario, OSError for a bad ``--rerun-serve``: refused before anything starts)."""
    if args.exit_after_replay and args.mavlink:
        raise ValueError("up: --exit-after-replay with --mavlink: a MAVLink link has no end to "
                         "wait for (Ctrl-C / SIGTERM stops the graph)")  # fmt: skip
    o = GraphOptions(args.flight, args.out_dir, args.speed, args.port, args.vehicle,
                     args.platform or _default_platform(args.sim), args.cc, nice=args.nice,
                     sim=args.sim, seed=args.seed, duration_s=args.duration,
                     tls=not args.no_tls, certs=args.certs,
                     recorder=not args.no_record, extra=qgc_extra(args.qgc),
                     rerun_serve=args.rerun_serve, mavlink=args.mavlink,
                     gps_input=args.gps_input, gps_input_rate=args.gps_input_rate)  # fmt: skip
    announce(o.rerun_serve, "up")
    return o


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav up``: run until Ctrl-C/SIGTERM (or the replay's end)."""
    try:
        o = graph_options(args)
    except (ValueError, KeyError, OSError) as exc:
        print(f"vdmnav up: {exc}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.INFO, format="%(asctime)s up %(levelname)s %(message)s")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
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


def qgc_extra(url: str | None) -> dict[str, list[str]]:
    """The GCS bridge's extra options for ``--qgc URL`` (none without)."""
    return {} if not url else {"gcs_bridge": ["--qgc", url]}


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
