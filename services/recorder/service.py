"""Recorder: every sample of ``vdmnav/<vehicle>/**`` into a flight log (``docs/log-format.md``).

Payloads are stored as received (after a successful decode; rejected payloads are counted, not
stored). Log time is the arrival time (host clock as GPS time) by default, or the message's own
stamp with ``log_time: stamp``. A key carries one message kind (``EXPECTED_KINDS``; a key not
listed keeps the first kind recorded on it): a payload of another kind is rejected and counted
``wrong_kind`` (a log with two kinds on one topic cannot be read back). The flight info is
written when the file is opened: scenario ``recorded`` (or ``--scenario``), ``t0_ns`` = start
time, duration 0, no outages (outage commands are in the ``cmd/gnss_outage`` channel).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import zenoh

from services.recorder.sink import FLUSH_S, RETRY_S, RotatingSink
from shared import keys
from shared.flightlog import FlightInfo
from shared.messages import Status
from shared.service import WRONG_KIND, Service, ServiceConfig, gps_now_ns

log = logging.getLogger(__name__)

ROTATE_MIN = 60.0  # default period of a new part [min] (``rotate_seconds``)


#: the message kind each known key carries (``status/<service>`` keys carry ``status``)
EXPECTED_KINDS: dict[str, str] = {
    keys.IMU: "imu", keys.GNSS_POS: "gnss_pos", keys.GNSS_VEL: "gnss_vel", keys.BARO: "baro",
    keys.AIRSPEED: "airspeed", keys.RPM: "rpm", keys.CC_RAW: "cc_raw", keys.CC: "cc",
    keys.TIME_SYNC: "time_sync", keys.TIME_MODEL: "status", keys.NAV_GIINAV: "nav",
    keys.NAV_GIINAV_INIT: "vdm_init", keys.NAV_VDM: "nav", keys.NAV_VDM_REPLAY: "nav",
    keys.REFERENCE_TRUTH: "reference", keys.REFERENCE_GNSS_POS: "gnss_pos",
    keys.REFERENCE_GNSS_VEL: "gnss_vel", keys.CMD_GNSS_OUTAGE: "gnss_outage",
}  # fmt: skip


def expected_kind(suffix: str) -> str | None:
    """The kind a key must carry, None if the key is not a known one."""
    if suffix.startswith(keys.STATUS + "/"):
        return "status"
    return EXPECTED_KINDS.get(suffix)


class Recorder(Service):
    """Writes the inbox into a :class:`RotatingSink` (counters ``written``, ``unwritten``:
    samples a full disk or an unwritable directory cost, ``file_failures``, ``files``)."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig, sink: RotatingSink):
        super().__init__(session, config)
        self.sink = sink
        self.by_stamp = config.get("log_time", "arrival") == "stamp"
        for name in ("written", "unwritten", "file_failures", "files"):
            self.counters[name] = 0
        self.kinds: dict[str, str] = {}  # kind of each key recorded so far
        self.subscribe("**")

    def handle(self, key: str, payload: bytes) -> None:
        """Store one payload under its key's suffix."""
        msg = self.decode(payload, key, check_values=False)  # a recorder keeps implausible data
        if msg is None:
            return
        try:
            suffix = keys.suffix_of(key)
        except ValueError as exc:
            self.reject(WRONG_KIND, key, str(exc))
            return
        want = expected_kind(suffix) or self.kinds.setdefault(suffix, msg.KIND)
        if want != msg.KIND:
            self.reject(WRONG_KIND, key, f"{msg.KIND} on a key that carries {want}")
            return
        now = gps_now_ns()
        log_ns = msg.t_ns if self.by_stamp and msg.t_ns > 0 else now
        self.sink.write(suffix, msg.KIND, payload, log_ns, max(msg.t_ns, 0))
        self._sync_counters()

    def _sync_counters(self) -> None:
        sink = getattr(self, "sink", None)  # status is first published by the base constructor
        if sink is not None:
            self.counters["written"] = sink.written
            self.counters["unwritten"] = sink.unwritten
            self.counters["file_failures"] = sink.failures
            self.counters["files"] = len(sink.files)

    def status(self) -> Status:
        """Status with the sink's counts."""
        self._sync_counters()
        return super().status()


def rotate_seconds(rotate_min: float | None) -> float | None:
    """The sink's rotation period [s] for ``--rotate-min`` (None or 0: one file, never rotated).

    The one thing in the recorder that grows with the file is the MCAP summary's chunk index,
    which the writer keeps until the file closes (0.4 kB per chunk, a chunk per 0.5-s flush:
    ~3 MB an hour); the default :data:`ROTATE_MIN` bounds it at that."""
    if rotate_min is None:
        return None
    minutes = float(rotate_min)
    if not minutes >= 0:  # NaN too
        raise ValueError(f"recorder: rotate_min must be >= 0 minutes, got {rotate_min!r}")
    return None if minutes == 0 else 60.0 * minutes


def output_path(template: str) -> str:
    """``{time}`` in the output path becomes the UTC start time ``YYYYmmddTHHMMSSZ`` (so a
    restarted recorder never overwrites a flight)."""
    return template.replace("{time}", time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()))


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Record until the stop event; the file is finished (summary written) on the way out.
    A file that cannot be created or written does not stop the recorder (``RotatingSink``)."""
    out = config.get("output")
    if not out:
        raise ValueError("recorder: give -o FLIGHT (output .mcap path)")
    path = Path(output_path(str(out)))

    def info() -> FlightInfo:
        return FlightInfo(
            scenario=str(config.get("scenario", "recorded")),
            platform=str(config.get("platform", "unknown")),
            t0_ns=gps_now_ns(),
            duration_s=0.0,
            outages=(),
            extra={"recorder": "vdmnav record", "vehicle": config.vehicle},
        )

    sink = RotatingSink(path, info, config.vehicle,
                        flush_s=float(config.get("flush_s", FLUSH_S)),
                        retry_s=float(config.get("retry_s", RETRY_S)),
                        rotate_s=rotate_seconds(config.get("rotate_min", ROTATE_MIN)))  # fmt: skip
    try:
        with Recorder(session, config, sink) as svc:
            svc.run_forever(svc.handle, sink.poll)
            svc.spin(svc.handle, 0.0)
    finally:
        sink.close()
    log.info("recorded %d samples into %s (%d not written)", sink.written,
             ", ".join(map(str, sink.files)) or "no file", sink.unwritten)  # fmt: skip
