"""Recorder: every sample of ``vdmnav/<vehicle>/**`` into a flight log (``docs/log-format.md``).

Payloads are stored as received (after a successful decode; rejected payloads are counted, not
stored). Log time is the arrival time (host clock as GPS time) by default, or the message's own
stamp with ``log_time: stamp``. The flight info is written when the file is opened: scenario
``recorded`` (or ``--scenario``), ``t0_ns`` = start time, duration 0, no outages (outage
commands are in the ``cmd/gnss_outage`` channel).
"""

from __future__ import annotations

import logging
import time

import zenoh

from shared import keys
from shared.flightlog import FlightInfo, FlightLogWriter
from shared.service import Service, ServiceConfig, gps_now_ns

log = logging.getLogger(__name__)


class Recorder(Service):
    """Writes the inbox into a :class:`FlightLogWriter`."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig, writer: FlightLogWriter):
        super().__init__(session, config)
        self.writer = writer
        self.by_stamp = config.get("log_time", "arrival") == "stamp"
        self.counters["written"] = 0
        self.subscribe("**")

    def handle(self, key: str, payload: bytes) -> None:
        """Store one payload under its key's suffix."""
        msg = self.decode(payload, key)
        if msg is None:
            return
        try:
            suffix = keys.suffix_of(key)
        except ValueError:
            self.count("rejected")
            return
        now = gps_now_ns()
        log_ns = msg.t_ns if self.by_stamp and msg.t_ns > 0 else now
        self.writer.write_payload(suffix, msg.KIND, payload, log_ns, max(msg.t_ns, 0))
        self.counters["written"] += 1


def output_path(template: str) -> str:
    """``{time}`` in the output path becomes the UTC start time ``YYYYmmddTHHMMSSZ`` (so a
    restarted recorder never overwrites a flight)."""
    return template.replace("{time}", time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()))


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Record until the stop event; the file is finished (summary written) on the way out."""
    out = config.get("output")
    if not out:
        raise ValueError("recorder: give -o FLIGHT (output .mcap path)")
    out = output_path(str(out))
    info = FlightInfo(
        scenario=str(config.get("scenario", "recorded")),
        platform=str(config.get("platform", "unknown")),
        t0_ns=gps_now_ns(),
        duration_s=0.0,
        outages=(),
        extra={"recorder": "vdmnav record", "vehicle": config.vehicle},
    )
    with (
        FlightLogWriter(out, info, vehicle=config.vehicle) as writer,
        Recorder(session, config, writer) as svc,
    ):
        svc.run_forever(svc.handle)
        svc.spin(svc.handle, 0.0)
        log.info("recorded %d samples into %s", svc.counters["written"], out)
