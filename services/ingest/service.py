"""Sensor ingest service: flight replay, the live simulator or PX4 over MAVLink onto the graph.

Publishes sensors on ``sensor/*``, ``autopilot/cc/raw``, ``time/sync``, reference truth on
``reference/truth``, GNSS always on ``reference/gnss/*`` and, outside outages, on
``sensor/gnss/*``. Listens to ``cmd/gnss_outage``; with ``gps_input`` (MAVLink source only) also
to ``nav/vdm``, whose solutions go back to the autopilot as ``GPS_INPUT``
(:mod:`services.ingest.gps_input`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Iterator

import zenoh

from services.ingest.gate import REPLAYED_SUFFIXES, OutageGate, route
from services.ingest.gps_input import GpsInputFeed
from shared import keys
from shared.commands import receive
from shared.messages import GnssOutageCommand, Message, NavSolution
from shared.service import WRONG_KIND, Service, ServiceConfig

log = logging.getLogger(__name__)

Sample = tuple[str, int, Message]  # (suffix, log time [ns], message)


class Ingest(Service):
    """A :class:`Service` that routes samples through the outage gate."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig) -> None:
        super().__init__(session, config)
        self.gate = OutageGate()
        self.publish_cc = config.get("cc", "log") != "off"
        self.subscribe(keys.CMD_GNSS_OUTAGE)
        for name in ("published", "skipped", "gnss_withheld", "outages"):
            self.counters[name] = 0
        #: the autopilot feed (``GPS_INPUT``), set by the MAVLink source when ``gps_input``
        self.feed: GpsInputFeed | None = None
        if config.get("gps_input"):
            self.subscribe(keys.NAV_VDM)
            self.counters.update(gps_input_sent=0, gps_input_solutions=0)

    def handle(self, key: str, payload: bytes) -> None:
        """Inbox handler: outage commands (typed, answered on ``ack/ingest``, counted) and, with
        ``gps_input``, the VDM's solutions for the autopilot."""
        if keys.suffix_of(key) == keys.NAV_VDM:
            self.on_solution(key, payload)
            return
        receive(self, key, payload, self.on_outage)

    def on_solution(self, key: str, payload: bytes) -> None:
        """A VDM solution: to the autopilot feed (if the link is up)."""
        msg = self.decode(payload, key)
        if not isinstance(msg, NavSolution):
            if msg is not None:
                self.reject(WRONG_KIND, key, f"expected a nav solution, got {msg.KIND}")
            return
        self.counters["gps_input_solutions"] += 1
        if self.feed is not None:
            self.feed.on_solution(msg)
            self.counters["gps_input_sent"] = self.feed.sent

    def on_outage(self, cmd: Message) -> str | None:
        """Apply one outage command (None: obeyed; else why not)."""
        assert isinstance(cmd, GnssOutageCommand)
        self.gate.command(cmd)  # ValueError: rejected with its text
        self.counters["outages"] = self.gate.started
        log.info("GNSS outage %s (%.1f s from t_ns=%d), command from %s at t_ns=%d",
                 "on" if cmd.active else "off", cmd.duration_s, self.gate.from_ns, cmd.source,
                 cmd.t_ns)  # fmt: skip
        return None

    def emit(self, suffix: str, msg: Message) -> None:
        """Publish one sample as routed by the outage gate."""
        if suffix not in REPLAYED_SUFFIXES or (suffix == keys.CC and not self.publish_cc):
            self.counters["skipped"] += 1
            return
        out = route(suffix, msg.t_ns, self.gate)
        if suffix in (keys.GNSS_POS, keys.GNSS_VEL) and suffix not in out:
            self.counters["gnss_withheld"] += 1
        for s in out:
            self.publish(s, msg)
        self.counters["published"] += 1
        self.metrics["outage_active"] = float(self.gate.withholding)

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait until some subscriber matches the IMU key (at most ``timeout_s``)."""
        pub = self.publisher(keys.IMU)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not self.stop.is_set():
            if _matching(pub):
                return True
            self.spin(self.handle, 0.05)
        return bool(_matching(pub))


def _matching(pub: zenoh.Publisher) -> bool:
    status: object = pub.matching_status
    return bool(getattr(status, "matching", status))


def replay(svc: Ingest, samples: Iterable[Sample], speed: float) -> int:
    """Publish ``samples`` paced by their log time divided by ``speed`` (``speed <= 0``: as
    fast as the blocking publishers allow). Commands are handled while waiting. Returns the
    number of samples read."""
    n = 0
    wall0 = time.monotonic()
    log0: int | None = None
    for suffix, log_ns, msg in samples:
        if svc.stop.is_set():
            break
        if log0 is None:
            log0 = log_ns
        if speed > 0:
            target = wall0 + (log_ns - log0) * 1e-9 / speed
            while not svc.stop.is_set() and (wait := target - time.monotonic()) > 0:
                svc.spin(svc.handle, min(wait, 0.1))
        elif n % 50 == 0:
            svc.spin(svc.handle, 0.0)
        t0 = time.perf_counter()
        svc.emit(suffix, msg)
        svc.record_processing(time.perf_counter() - t0)
        n += 1
    svc.spin(svc.handle, 0.0)
    return n


def flight_samples(path: str) -> Iterator[Sample]:
    """Samples of a flight log in arrival order."""
    from shared.flightlog import read_flight

    yield from read_flight(path).messages()


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Run the ingest service until its source ends (replay, simulation) or the stop event."""
    if config.get("gps_input") and not config.get("mavlink"):
        raise ValueError("ingest: --gps-input needs the MAVLink source (--mavlink ENDPOINT)")
    with Ingest(session, config) as svc:
        wait_s = float(config.get("wait_subscribers", 0.0))
        if wait_s > 0 and not svc.wait_for_subscribers(wait_s):
            log.warning("no subscriber after %.1f s; starting anyway", wait_s)
        source = config.get("replay")
        mav = config.get("mavlink")
        sim = config.get("sim")
        if source:
            n = replay(svc, flight_samples(str(source)), float(config.get("speed", 1.0)))
            log.info("replay of %s done: %d samples", source, n)
            linger(svc, float(config.get("linger", 0.0)))
        elif sim:
            from services.ingest.sim_source import run_sim

            n = run_sim(svc, config)
            log.info("live simulation of %s done: %d samples", sim, n)
            linger(svc, float(config.get("linger", 0.0)))
        elif mav:
            from services.ingest.mavlink import run_mavlink

            run_mavlink(svc, str(mav))
        else:
            raise ValueError("ingest: give --replay FLIGHT, --sim SCENARIO or --mavlink ENDPOINT")


def linger(svc: Ingest, seconds: float) -> None:
    """Keep handling commands and publishing status for ``seconds`` [s] (or until stopped)."""
    end = time.monotonic() + seconds
    while not svc.stop.is_set() and time.monotonic() < end:
        svc.spin(svc.handle, 0.1)
