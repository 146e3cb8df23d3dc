"""PX4 over MAVLink (pymavlink, UDP) as the ingest source.

Reads HIGHRES_IMU or SCALED_IMU, GPS_RAW_INT, SERVO_OUTPUT_RAW or ACTUATOR_OUTPUT_STATUS,
HIGHRES_IMU's pressure fields or SCALED_PRESSURE (baro and airspeed, at most ``air_rate_hz``
each, default 20), SYSTEM_TIME and TIMESYNC (conversions in :mod:`services.ingest.px4`). Clock
pairs (from SYSTEM_TIME by default, or from our TIMESYNC round trips with ``clock: timesync``)
are published on ``time/sync`` and feed a local clock model that stamps the sensors in GPS
time; samples that arrive before the model is valid are counted as ``unsynced`` and dropped.
Commands go out on ``autopilot/cc/raw`` in autopilot time (the time-sync service re-tags them).
"""

from __future__ import annotations

import logging
import os
import time
from typing import TYPE_CHECKING, Any

os.environ.setdefault("MAVLINK20", "1")  # PX4 speaks MAVLink 2; pymavlink reads this at import
from pymavlink import mavutil  # noqa: E402

from services.ingest import px4
from services.ingest.gps_input import DEFAULT_RATE_HZ, GpsInputFeed
from services.time_sync.rls import ClockModel
from shared import keys
from shared.gpstime import gps_now_ns, unix_us_to_gps_ns
from shared.messages import Airspeed, Baro, ControlCommandRaw, Message, TimeSync

if TYPE_CHECKING:
    from services.ingest.service import Ingest

log = logging.getLogger(__name__)

COMPANION_COMPONENT = 191  # MAV_COMP_ID_ONBOARD_COMPUTER
TIMESYNC_PERIOD_S = 1.0


class Px4Link:
    """State of one MAVLink connection: clock model, unwrapper, last IMU stamp."""

    def __init__(self, svc: Ingest, url: str) -> None:
        self.svc = svc
        self.conn: Any = mavutil.mavlink_connection(
            url,
            source_system=int(svc.config.get("mav_sysid", 1)),
            source_component=COMPANION_COMPONENT,
            dialect="common",
        )
        self.clock = ClockModel(sigma_s=float(svc.config.get("sigma_s", 2e-3)))
        self.clock_source = str(svc.config.get("clock", "system_time"))
        self.servo_map = px4.parse_servo_map(
            str(svc.config.get("servo_map", "3:throttle,1:surface,2:surface,4:surface"))
        )
        self.unwrap = px4.Unwrapper()
        self.last_imu_ap_ns: int | None = None
        rate = float(svc.config.get("air_rate_hz", 20.0))
        self.air_period_ns = round(1e9 / rate) if rate > 0 else 0
        self.last_air_ns = {keys.BARO: -(2**62), keys.AIRSPEED: -(2**62)}
        self.next_timesync = time.monotonic()
        for name in ("mav_received", "unsynced", "clock_pairs"):
            svc.counters[name] = 0

    def close(self) -> None:
        """Close the socket."""
        self.conn.close()

    def poll(self, max_n: int = 200) -> int:
        """Handle up to ``max_n`` waiting MAVLink messages; returns how many."""
        n = 0
        while n < max_n:
            m = self.conn.recv_match(blocking=False)
            if m is None:
                break
            n += 1
            t0 = time.perf_counter()
            self.on_message(m)
            self.svc.record_processing(time.perf_counter() - t0)
        self.svc.counters["mav_received"] += n
        if time.monotonic() >= self.next_timesync:
            self.next_timesync = time.monotonic() + TIMESYNC_PERIOD_S
            self.conn.mav.timesync_send(0, gps_now_ns())
        return n

    def _gps(self, t_ap_ns: int) -> int | None:
        if not self.clock.valid:
            self.svc.count("unsynced")
            return None
        return self.clock.to_gps_ns(t_ap_ns)

    def _emit(self, suffix: str, msg: Message) -> None:
        self.svc.emit(suffix, msg)

    def _pair(self, t_ap_ns: int, t_gps_ns: int, source: str) -> None:
        self.clock.update(t_ap_ns, t_gps_ns)
        self.svc.counters["clock_pairs"] += 1
        self.svc.publish(keys.TIME_SYNC, TimeSync(t_ns=t_gps_ns, source=source, t_ap_ns=t_ap_ns))

    def on_message(self, m: Any) -> None:
        """Dispatch one MAVLink message."""
        kind = m.get_type()
        if kind == "SYSTEM_TIME":
            pair = px4.system_time_pair(m)
            if pair is not None and self.clock_source == "system_time":
                self._pair(*pair, source="px4.system_time")
        elif kind == "TIMESYNC":
            self.on_timesync(m)
        elif kind in ("HIGHRES_IMU", "SCALED_IMU"):
            self.on_imu(m, kind)
        elif kind == "GPS_RAW_INT":
            self.on_gps(m)
        elif kind == "SCALED_PRESSURE":
            t = self._gps(int(m.time_boot_ms) * 10**6)
            if t is not None:
                self.on_air(*px4.scaled_pressure_air(m, t))
        elif kind in ("SERVO_OUTPUT_RAW", "ACTUATOR_OUTPUT_STATUS"):
            t_ap = (
                self.unwrap.unwrap(int(m.time_usec))
                if kind == "SERVO_OUTPUT_RAW"
                else int(m.time_usec)
            )
            u = (
                px4.servo_u(m, self.servo_map)
                if kind == "SERVO_OUTPUT_RAW"
                else px4.actuator_u(m, self.servo_map)
            )
            self._emit(keys.CC_RAW, ControlCommandRaw(0, px4.SOURCE, t_ap * 1000, u))

    def on_timesync(self, m: Any) -> None:
        """Answer the autopilot's requests; turn replies to ours into clock pairs."""
        now = gps_now_ns()
        if m.tc1 == 0:
            self.conn.mav.timesync_send(now, m.ts1)
        elif self.clock_source == "timesync" and 0 < now - m.ts1 < 100_000_000:
            self._pair(int(m.tc1), (now + int(m.ts1)) // 2, "px4.timesync")

    def on_imu(self, m: Any, kind: str) -> None:
        """IMU sample, stamped at the autopilot time of the message."""
        t_ap_ns = int(m.time_usec) * 1000 if kind == "HIGHRES_IMU" else int(m.time_boot_ms) * 10**6
        self.unwrap.see(t_ap_ns // 1000)
        dt = 0.01 if self.last_imu_ap_ns is None else (t_ap_ns - self.last_imu_ap_ns) * 1e-9
        self.last_imu_ap_ns = t_ap_ns
        t = self._gps(t_ap_ns)
        if t is None or not 0 < dt < 1.0:
            return
        msg = px4.imu_highres(m, t, dt) if kind == "HIGHRES_IMU" else px4.imu_scaled(m, t, dt)
        self._emit(keys.IMU, msg)
        if kind == "HIGHRES_IMU":
            self.on_air(*px4.highres_air(m, t))

    def on_air(self, baro: Baro | None, tas: Airspeed | None) -> None:
        """Baro and airspeed samples, each stream thinned to ``air_rate_hz``."""
        for suffix, msg in ((keys.BARO, baro), (keys.AIRSPEED, tas)):
            if msg is not None and msg.t_ns - self.last_air_ns[suffix] >= self.air_period_ns:
                self.last_air_ns[suffix] = msg.t_ns
                self._emit(suffix, msg)

    def on_gps(self, m: Any) -> None:
        """GNSS position and velocity."""
        t_us = int(m.time_usec)
        if t_us >= px4.UNIX_EPOCH_US_MIN:
            t: int | None = unix_us_to_gps_ns(t_us)  # UNIX us (UTC) -> GPS ns
        else:
            t = self._gps(t_us * 1000)
        if t is None:
            return
        pv = px4.gnss(m, t)
        if pv is not None:
            self._emit(keys.GNSS_POS, pv[0])
            self._emit(keys.GNSS_VEL, pv[1])


def run_mavlink(svc: Ingest, url: str) -> None:
    """Serve the MAVLink source until the stop event."""
    link = Px4Link(svc, url)
    when = svc.config.get("gps_input")
    if when:
        rate = float(svc.config.get("gps_input_rate", DEFAULT_RATE_HZ))
        svc.feed = GpsInputFeed(link.conn, str(when), rate)
        log.info("VDM solutions to the autopilot as GPS_INPUT (%s)", when)
    svc.publish_status()  # announces the link's counters: the socket is ready
    log.info("MAVLink source on %s", url)
    try:
        while not svc.stop.is_set():
            n = link.poll()
            svc.spin(svc.handle, 0.0 if n else 0.002)
    finally:
        link.close()
