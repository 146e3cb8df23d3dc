"""The VDM solution back to the autopilot as MAVLink ``GPS_INPUT`` (an option, off by default).

A PX4 (``GPS_1_CONFIG`` on the companion link, ``SENS_GPS_PRIME``) or ArduPilot
(``GPS1_TYPE = 14``, MAV) vehicle then navigates on the VDM's position when its own receiver is
lost. ``when``: ``coasting`` (default) sends only while the VDM is coasting (no GNSS accepted
recently: the autopilot's receiver is out as well), ``always`` every solution. At most
``rate_hz`` messages a second.

Fields: ``lat``/``lon`` [deg 1e7] and ``alt`` [m] of the solution (``alt`` AMSL, as MAVLink
defines it: the ellipsoidal height minus the geoid undulation, :mod:`shared.geoid`; without the
``geoid`` extra the ellipsoidal height); ``vn``/``ve``/``vd`` [m/s]; ``horiz_accuracy`` = hypot of
the north/east 1-sigma, ``vert_accuracy`` the down 1-sigma [m], ``speed_accuracy`` the largest
velocity 1-sigma [m/s]; ``hdop``/``vdop`` the same accuracies (a 1-m range error); GPS week and
milliseconds of the week from the solution's GPS time (counted from 1980-01-06), ``time_usec``
its UTC as UNIX time [us] (:mod:`shared.gpstime`);
``fix_type`` 3 (3D) while the VDM is healthy, 0 (no fix) when its health flags are up, so the
autopilot stops using it (not for ``overload`` alone: an epoch run with load shedding,
``services/vdm/shed.py``, is a valid solution); ``satellites_visible`` a nominal count (autopilots
refuse fixes with few satellites; the VDM has none); ``yaw`` 0 (not given).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from shared.geoid import ellipsoidal_to_amsl
from shared.gpstime import gps_ns_to_unix_us, gps_week_ms
from shared.messages import NavSolution
from vdm_estimator.core.health import OVERLOAD

WHEN = ("coasting", "always")
FIX_3D, NO_FIX = 3, 0
NOMINAL_SATELLITES = 10
#: messages a second at most, unless configured (``--gps-input-rate``)
DEFAULT_RATE_HZ = 5.0


def gps_input_fields(msg: NavSolution, gps_id: int = 0) -> dict[str, Any]:
    """The ``GPS_INPUT`` fields of one solution (module docstring)."""
    week, week_ms = gps_week_ms(msg.t_ns)
    sn, se, sd = msg.sigma_pos_ned
    h_acc, v_acc = float(math.hypot(sn, se)), float(sd)
    return {
        "time_usec": gps_ns_to_unix_us(msg.t_ns),
        "gps_id": gps_id,
        "ignore_flags": 0,
        "time_week_ms": week_ms,
        "time_week": week,
        "fix_type": FIX_3D if msg.health & ~OVERLOAD == 0 else NO_FIX,
        "lat": int(round(math.degrees(msg.lla[0]) * 1e7)),
        "lon": int(round(math.degrees(msg.lla[1]) * 1e7)),
        "alt": ellipsoidal_to_amsl(float(msg.lla[2]), msg.lla[0], msg.lla[1]),
        "hdop": h_acc,
        "vdop": v_acc,
        "vn": float(msg.v_n[0]),
        "ve": float(msg.v_n[1]),
        "vd": float(msg.v_n[2]),
        "speed_accuracy": float(max(msg.sigma_vel_n)),
        "horiz_accuracy": h_acc,
        "vert_accuracy": v_acc,
        "satellites_visible": NOMINAL_SATELLITES,
        "yaw": 0,
    }


class GpsInputFeed:
    """Sends ``GPS_INPUT`` on a pymavlink connection (the ingest's link to the autopilot)."""

    def __init__(
        self,
        conn: Any,
        when: str = "coasting",
        rate_hz: float = DEFAULT_RATE_HZ,
        gps_id: int = 0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if when not in WHEN:
            raise ValueError(f"gps_input: when must be one of {WHEN}, got {when!r}")
        if not rate_hz > 0:
            raise ValueError(f"gps_input: rate_hz must be > 0, got {rate_hz}")
        self.conn, self.when, self.gps_id, self.clock = conn, when, gps_id, clock
        self.min_period_s = 1.0 / rate_hz
        self.last_sent = -math.inf
        self.sent = 0  #: messages sent (the ingest's ``gps_input_sent``)

    def on_solution(self, msg: NavSolution) -> bool:
        """Send one solution if due (``when``, rate); returns whether it was sent."""
        if self.when == "coasting" and not msg.coasting:
            return False
        now = self.clock()
        if now - self.last_sent < self.min_period_s:
            return False
        self.last_sent = now
        f = gps_input_fields(msg, self.gps_id)
        self.conn.mav.gps_input_send(*(f[k] for k in FIELD_ORDER))
        self.sent += 1
        return True


#: argument order of pymavlink's ``gps_input_send``
FIELD_ORDER = ("time_usec", "gps_id", "ignore_flags", "time_week_ms", "time_week", "fix_type",
               "lat", "lon", "alt", "hdop", "vdop", "vn", "ve", "vd", "speed_accuracy",
               "horiz_accuracy", "vert_accuracy", "satellites_visible", "yaw")  # fmt: skip
