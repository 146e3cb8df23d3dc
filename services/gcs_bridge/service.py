"""GCS bridge (ground side): navigation solutions and reference into rerun, optionally QGC.

Subscribes ``nav/vdm``, ``nav/giinav``, ``reference/truth``, ``reference/gnss/pos`` and
``cmd/gnss_outage`` and logs them on the flight's GPS time (the samples' stamps: timeline
``gps_time``, :mod:`services.gcs_bridge.rerun_log`), so every bridge agrees on when things
happened. Each source is logged at most once per ``1 / log_rate_hz`` slot of GPS time (default
10 Hz: rerun logging costs ~0.5 ms a sample, a 100 Hz solution at 8x replay would not keep up);
the slots are counted from the GPS epoch, so two bridges keep the same samples. Counters
``decimated`` (not logged) and ``unmatched`` (solutions no reference covered) next to the base
``dropped`` (inbox overflow). GNSS fixes (``reference/gnss/pos``) also give the QGC link its
home. See :mod:`services.gcs_bridge.rerun_log` for the entities,
:mod:`services.gcs_bridge.serve_address` for serving the live view and
:mod:`services.gcs_bridge.qgc` for the MAVLink side.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import zenoh

from services.gcs_bridge.rerun_log import RerunLog
from services.gcs_bridge.serve_address import ServeAddress, parse_serve_address
from services.gcs_bridge.track import ReferenceTrack, SolutionTrack, to_frame
from shared import keys
from shared.messages import GnssOutageCommand, GnssPos, Message, NavSolution, Reference
from shared.service import WRONG_KIND, Service, ServiceConfig

log = logging.getLogger(__name__)

NAV_SOURCES = {keys.NAV_VDM: "vdm", keys.NAV_GIINAV: "giinav"}
DEFAULT_LOG_RATE_HZ = 10.0  # rerun logs per source per flight second (a display, not a log)
SUBSCRIBED = (*NAV_SOURCES, keys.REFERENCE_TRUTH, keys.REFERENCE_GNSS_POS, keys.CMD_GNSS_OUTAGE)


class GcsBridge(Service):
    """Streams what it receives into rerun; forwards the VDM solution to QGC when enabled."""

    def __init__(
        self, session: zenoh.Session, config: ServiceConfig, out: RerunLog, qgc: Any = None
    ) -> None:
        super().__init__(session, config)
        self.out = out
        self.qgc = qgc
        self.frame = str(config.get("frame", "ned"))
        self.ref = ReferenceTrack()
        self.tracks = {name: SolutionTrack() for name in NAV_SOURCES.values()}
        rate = float(config.get("log_rate_hz", DEFAULT_LOG_RATE_HZ))
        self.min_dt_ns = round(1e9 / rate) if rate > 0 else 0
        self._last_slot: dict[str, int] = {}  # GPS-time slot of each source's last logged
        self.now_ns = -1  # newest flight (GPS) time seen in a solution, reference or fix
        self.outage_end_ns: int | None = None  # end of the timed outage in progress [GPS ns]
        self.coasting = False  # the VDM's coasting flag last logged
        for suffix in SUBSCRIBED:
            self.subscribe(suffix)
        self.counters.update(logged=0, reference=0, decimated=0, unmatched=0)

    def due(self, source: str, t_ns: int) -> bool:
        """Whether a sample of ``source`` stamped ``t_ns`` is logged: the first one of each
        ``1 / log_rate_hz`` slot of GPS time (slot ``t_ns // min_dt_ns``, the same in every
        bridge whenever it started); counts ``decimated`` otherwise."""
        if self.min_dt_ns <= 0:
            return True
        slot = t_ns // self.min_dt_ns
        if self._last_slot.get(source) == slot:
            self.counters["decimated"] += 1
            return False
        self._last_slot[source] = slot
        return True

    def handle(self, key: str, payload: bytes) -> None:
        """Inbox handler."""
        msg = self.decode(payload, key)
        if msg is None:
            return
        suffix = keys.suffix_of(key)
        if isinstance(msg, NavSolution | Reference | GnssPos):
            self.now_ns = max(self.now_ns, msg.t_ns)
        self._end_outage()
        if isinstance(msg, NavSolution) and suffix in NAV_SOURCES:
            self.on_nav(NAV_SOURCES[suffix], msg)
        elif isinstance(msg, Reference):
            self.on_reference(msg)
        elif isinstance(msg, GnssPos):
            if self.qgc is not None:
                self.qgc.see_fix(msg.lla)
            if self.ref.origin is not None and self.due("gnss", msg.t_ns):
                p = to_frame(self._ned(msg.lla), self.frame)
                self.out.position("gnss", msg.t_ns, p)
        elif isinstance(msg, GnssOutageCommand):
            self.on_outage(msg)
        else:
            self._unexpected(key, msg)

    def _unexpected(self, key: str, msg: Message) -> None:
        self.reject(WRONG_KIND, key, f"unexpected {msg.KIND}")

    def _ned(self, lla: tuple[float, float, float]) -> np.ndarray:
        from shared.earth import lla_to_ned

        assert self.ref.origin is not None
        return lla_to_ned(np.asarray(lla, dtype=float), self.ref.origin)

    def on_outage(self, msg: GnssOutageCommand) -> None:
        """``status/outage`` 1 from the outage's start (its ``start_t_ns``, else the newest
        flight time seen: ingest starts it on arrival), 0 at a stop; a timed outage's end is
        logged once the flight time passes it, unless another command came first."""
        start_ns = msg.start_t_ns if msg.start_t_ns > 0 else self.now_ns
        self.out.scalar("status/outage", start_ns, float(msg.active))
        timed = msg.active and msg.duration_s > 0
        self.outage_end_ns = start_ns + round(msg.duration_s * 1e9) if timed else None
        self._end_outage()

    def _end_outage(self) -> None:
        end = self.outage_end_ns
        if end is not None and self.now_ns >= end:
            self.out.scalar("status/outage", end, 0.0)
            self.outage_end_ns = None

    def on_reference(self, msg: Reference) -> None:
        """Log the reference point and flush solutions waiting for it."""
        p = self.ref.add(msg.t_ns, np.asarray(msg.lla, dtype=float))
        self.counters["reference"] += 1
        if self.due("reference", msg.t_ns):
            self.out.position("reference", msg.t_ns, to_frame(p, self.frame))
        for name, track in self.tracks.items():
            self._log_errors(name, track.flush(self.ref))

    def on_nav(self, name: str, msg: NavSolution) -> None:
        """Queue a solution; log the ones with a reference; forward VDM to QGC."""
        if name == "vdm" and self.qgc is not None:
            self.qgc.send_solution(msg)
        if name == "vdm" and msg.coasting != self.coasting:  # every change, not decimated
            self.coasting = msg.coasting
            self.out.scalar("status/vdm/coasting", msg.t_ns, float(msg.coasting))
        if not self.due(name, msg.t_ns):
            return
        sig = float(np.hypot(msg.sigma_pos_ned[0], msg.sigma_pos_ned[1]))
        errors = self.tracks[name].add(msg.t_ns, np.asarray(msg.lla, dtype=float), self.ref, sig)
        self._log_errors(name, errors)

    def _log_errors(self, name: str, errors: list[Any]) -> None:
        for e in errors:
            self.out.position(name, e.t_ns, to_frame(e.ned, self.frame))
            self.out.scalar(f"error/{name}/horizontal", e.t_ns, e.horizontal_m)
            self.out.scalar(f"error/{name}/sigma_h", e.t_ns, e.sigma_h_m)
            self.counters["logged"] += 1
        self.counters["unmatched"] = sum(t.dropped for t in self.tracks.values())

    def tick(self) -> None:
        """Between spins: QGC traffic (heartbeats, incoming commands)."""
        if self.qgc is not None:
            self.qgc.poll(self)


def serve_address(config: ServiceConfig) -> ServeAddress | None:
    """Where to serve the live view: option ``serve`` (``[HOST:]PORT``, from the command line
    or the YAML section), else ``serve_port`` (on 127.0.0.1), else nowhere."""
    serve, port = config.get("serve"), config.get("serve_port")
    if serve is not None and port is not None:
        raise ValueError("gcs_bridge: give --serve or --serve-port, not both")
    if serve is None:
        return None if port is None else parse_serve_address(str(port))
    return serve if isinstance(serve, ServeAddress) else parse_serve_address(str(serve))


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Run until the stop event; the ``.rrd`` is completed on the way out."""
    serve = serve_address(config)
    out = RerunLog(config.get("rrd"), serve, str(config.get("frame", "ned")))
    if serve is not None:
        log.info("%s", serve.hint())
        if config.get("web"):
            import rerun as rr

            rr.serve_web_viewer(open_browser=False, connect_to=out.uri)
    qgc = None
    if config.get("qgc"):
        from services.gcs_bridge.qgc import QgcLink
        from services.gcs_bridge.qgc_signing import load_signing_key

        key_file = config.get("qgc_signing_key")
        key = load_signing_key(str(key_file)) if key_file else None
        qgc = QgcLink(str(config.get("qgc")), int(config.get("qgc_sysid", 42)), signing_key=key)
    try:
        with GcsBridge(session, config, out, qgc) as svc:
            svc.run_forever(svc.handle, svc.tick)
    finally:
        out.close()
        if qgc is not None:
            qgc.close()
