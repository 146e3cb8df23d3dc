"""MAVLink to QGroundControl: the VDM solution as a second vehicle; MAV_CMD_USER_1 -> outage.

The bridge speaks as system ``sysid`` component 1:

- HEARTBEAT once a second (fixed wing, generic autopilot, active), with it ESTIMATOR_STATUS of
  the latest solution (flags: :func:`~services.gcs_bridge.qgc_status.estimator_flags`;
  ``pos_horiz_accuracy`` = hypot of the north/east 1-sigma, ``pos_vert_accuracy`` = the down
  1-sigma [m]; the test ratios are 0: the solution carries no innovation ratios), and every
  ``HOME_PERIOD_S`` HOME_POSITION once a home is known;
- GLOBAL_POSITION_INT and ATTITUDE for each VDM solution (at most ``rate_hz``); ATTITUDE's
  rollspeed/pitchspeed/yawspeed are the solution's body rate ``omega_b``; ``alt`` is the
  solution's AMSL height (its ellipsoidal height minus the geoid undulation,
  :mod:`shared.geoid`), ``relative_alt`` its height above home (0 while no home is known);
- STATUSTEXT on estimator changes (coasting, health bits, health resets, mode), at most one a
  second (:class:`~services.gcs_bridge.qgc_status.Announcer`).

Home is the autopilot's HOME_POSITION when one arrives on the link (from another system, e.g.
through a MAVLink router), else the first GNSS fix the bridge sees (:meth:`QgcLink.see_fix`).
Home is kept ellipsoidal: an autopilot's HOME_POSITION altitude (AMSL) gets the geoid
undulation added, ours goes out AMSL. (Without the ``geoid`` extra AMSL and ellipsoidal heights
are taken as equal, as :func:`shared.geoid.missing_reason` says.)

A COMMAND_LONG ``MAV_CMD_USER_1`` (31010) addressed to ``sysid`` becomes a
:class:`GnssOutageCommand` on ``cmd/gnss_outage``: ``param1`` 1 = start, 0 = stop; ``param2`` =
duration [s] (0 = until stopped). It is acknowledged with COMMAND_ACK (ACCEPTED, or DENIED
for a negative duration). Parameter requests and the other commands QGroundControl sends on
connecting are answered by :mod:`services.gcs_bridge.qgc_requests`.

Only requests addressed to our own system id are obeyed (a broadcast, target 0, is not a
command to this vehicle); others are counted (``qgc_wrong_target``). With a signing key
(``signing_key``: :func:`~services.gcs_bridge.qgc_signing.load_signing_key`) the link uses
MAVLink 2 signing: every message sent is signed and an incoming message that is unsigned
or badly signed is dropped by pymavlink and counted (``qgc_bad_signature``);
QGroundControl must be set up with the same key.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from shared import keys
from shared.geoid import amsl_to_ellipsoidal, ellipsoidal_to_amsl
from shared.messages import GnssOutageCommand, NavSolution
from shared.rotations import euler_from_quat
from shared.service import gps_now_ns

os.environ.setdefault("MAVLINK20", "1")  # pymavlink reads this at import
from pymavlink import mavutil  # noqa: E402

from services.gcs_bridge.qgc_requests import (  # noqa: E402
    answer_command,
    answer_mission_list,
    answer_param,
)
from services.gcs_bridge.qgc_status import Announcer, estimator_flags  # noqa: E402

if TYPE_CHECKING:
    from shared.service import Service

MAV_CMD_USER_1 = 31010
_BAD = object()  # a packet pymavlink could not parse
HEARTBEAT_PERIOD_S = 1.0
HOME_PERIOD_S = 5.0
#: incoming messages with a target system: obeyed or answered only when addressed to us
TARGETED = ("COMMAND_LONG", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
            "MISSION_REQUEST_LIST")  # fmt: skip


def _e7(rad: float) -> int:
    return int(round(math.degrees(rad) * 1e7))


class QgcLink:
    """One MAVLink UDP link to QGroundControl (e.g. ``udpout:127.0.0.1:14550``); ``clock`` is
    the monotonic clock [s] of the rate limits and periods."""

    def __init__(
        self,
        url: str,
        sysid: int = 42,
        rate_hz: float = 10.0,
        signing_key: bytes | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not 1 <= sysid <= 255:
            raise ValueError(f"qgc sysid must be 1..255, got {sysid}")
        if signing_key is not None and len(signing_key) != 32:
            raise ValueError(f"qgc signing key must be 32 bytes, got {len(signing_key)}")
        if not rate_hz > 0:
            raise ValueError(f"qgc rate_hz must be > 0, got {rate_hz}")
        self.sysid = sysid
        self.conn: Any = mavutil.mavlink_connection(
            url, source_system=sysid, source_component=1, dialect="common"
        )
        self.signed = signing_key is not None
        if signing_key is not None:
            # no allow_unsigned_callback: unsigned and badly signed messages are refused
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.clock = clock
        self.min_period_s = 1.0 / rate_hz
        self.last_sent = -math.inf
        self.next_heartbeat = -math.inf
        self.next_home = -math.inf
        self.t_start = clock()
        #: home [rad, rad, m] and where it came from (``gnss`` or ``autopilot``)
        self.home: tuple[float, float, float] | None = None
        self.home_source = ""
        self.latest: NavSolution | None = None
        self.announcer = Announcer()
        self.commands = 0

    def close(self) -> None:
        """Close the socket."""
        self.conn.close()

    def _boot_ms(self) -> int:
        return int((self.clock() - self.t_start) * 1000) & 0xFFFFFFFF

    def see_fix(self, lla: tuple[float, float, float]) -> None:
        """A GNSS fix [rad, rad, m]: the home while neither a fix nor the autopilot gave one."""
        if self.home is None:
            self.home, self.home_source = (float(lla[0]), float(lla[1]), float(lla[2])), "gnss"
            self.next_home = -math.inf  # announce it at the next poll

    def send_solution(self, msg: NavSolution) -> None:
        """GLOBAL_POSITION_INT and ATTITUDE of one solution (rate-limited); every solution
        feeds the estimator status and the STATUSTEXT announcer."""
        self.latest = msg
        self.announcer.observe(msg)
        now = self.clock()
        if now - self.last_sent < self.min_period_s:
            return
        self.last_sent = now
        lat, lon, h = msg.lla
        h_home = self.home[2] if self.home is not None else h
        h_amsl = ellipsoidal_to_amsl(h, lat, lon)
        vn, ve, vd = msg.v_n
        roll, pitch, yaw = (float(a) for a in euler_from_quat(np.asarray(msg.q_nb)))
        hdg = int(round(math.degrees(yaw) % 360.0 * 100)) % 36000
        self.conn.mav.global_position_int_send(
            self._boot_ms(), _e7(lat), _e7(lon), int(round(h_amsl * 1000)),
            int(round((h - h_home) * 1000)),
            int(round(vn * 100)), int(round(ve * 100)), int(round(vd * 100)), hdg,
        )  # fmt: skip
        p, q, r = (float(w) for w in msg.omega_b)
        self.conn.mav.attitude_send(self._boot_ms(), roll, pitch, yaw, p, q, r)

    def send_home(self) -> None:
        """HOME_POSITION of the known home (local x, y, z and approach 0: no local frame)."""
        assert self.home is not None
        lat, lon, h = self.home
        h_amsl = ellipsoidal_to_amsl(h, lat, lon)
        self.conn.mav.home_position_send(
            _e7(lat), _e7(lon), int(round(h_amsl * 1000)), 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0],
            0.0, 0.0, 0.0,
        )  # fmt: skip

    def _send_estimator_status(self, sol: NavSolution) -> None:
        n, e, d = sol.sigma_pos_ned
        self.conn.mav.estimator_status_send(
            self._boot_ms() * 1000, estimator_flags(sol.health, sol.coasting),
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, float(math.hypot(n, e)), float(d),
        )  # fmt: skip

    def poll(self, svc: Service) -> None:
        """Periodic messages when due; answer what arrived (commands, requests, home)."""
        now = self.clock()
        if now >= self.next_heartbeat:
            self.next_heartbeat = now + HEARTBEAT_PERIOD_S
            self.conn.mav.heartbeat_send(
                mavutil.mavlink.MAV_TYPE_FIXED_WING,
                mavutil.mavlink.MAV_AUTOPILOT_GENERIC,
                mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                0,
                mavutil.mavlink.MAV_STATE_ACTIVE,
            )
            if self.latest is not None:
                self._send_estimator_status(self.latest)
        if self.home is not None and now >= self.next_home:
            self.next_home = now + HOME_PERIOD_S
            self.send_home()
        if (line := self.announcer.due(now)) is not None:
            self.conn.mav.statustext_send(*line)
            svc.count("qgc_statustext")
        while (m := self._recv(svc)) is not None:
            self._dispatch(m, svc)

    def _dispatch(self, m: Any, svc: Service) -> None:
        kind = m.get_type()
        if kind == "HOME_POSITION" and m.get_srcSystem() != self.sysid:
            lat, lon = math.radians(m.latitude * 1e-7), math.radians(m.longitude * 1e-7)
            self.home = (lat, lon, amsl_to_ellipsoidal(m.altitude * 1e-3, lat, lon))
            if self.home_source != "autopilot":
                self.home_source, self.next_home = "autopilot", -math.inf
            return
        if kind not in TARGETED:
            return
        if m.target_system != self.sysid or m.target_component not in (0, 1):
            svc.count("qgc_wrong_target")
        elif kind == "COMMAND_LONG" and m.command == MAV_CMD_USER_1:
            self.on_user_1(m, svc)
        else:  # parameters, mission lists and the other commands: qgc_requests
            svc.count("qgc_requests")
            if kind == "COMMAND_LONG":
                answer_command(self, m)
            elif kind == "MISSION_REQUEST_LIST":
                answer_mission_list(self, m)
            else:
                answer_param(self, m, svc)

    def _refused(self) -> int:
        """Messages pymavlink's signing refused so far (badly signed + unsigned)."""
        sig = self.conn.mav.signing
        return int(sig.badsig_count + sig.reject_count) if self.signed else 0

    def _recv(self, svc: Service) -> Any:
        """The next incoming message (None when none is waiting); refused ones are counted."""
        while True:
            before = self._refused()
            try:
                m = self.conn.recv_match(blocking=False)
            except Exception:  # pymavlink raises MAVError (and others) on a garbled packet
                m = _BAD
            bad = m is _BAD or (m is not None and m.get_type() == "BAD_DATA")
            # an unsigned message comes back as BAD_DATA "Invalid signature" (pymavlink 2.4)
            unsigned = bad and m is not _BAD and "signature" in str(getattr(m, "reason", ""))
            refused = max(self._refused() - before, int(unsigned))
            if refused:
                svc.count("qgc_bad_signature", refused)
            elif bad:
                svc.count("qgc_malformed")
            if m is None or (m is not _BAD and m.get_type() != "BAD_DATA"):
                return m

    def on_user_1(self, m: Any, svc: Service) -> None:
        """Publish the outage command and acknowledge it."""
        duration = float(m.param2)
        ok = duration >= 0.0 and math.isfinite(duration)
        result = mavutil.mavlink.MAV_RESULT_ACCEPTED if ok else mavutil.mavlink.MAV_RESULT_DENIED
        if ok:
            active = m.param1 >= 0.5
            cmd = GnssOutageCommand(gps_now_ns(), "qgc", active, duration if active else 0.0)
            svc.publish(keys.CMD_GNSS_OUTAGE, cmd)
            self.commands += 1
            svc.counters["qgc_commands"] = self.commands
        self.conn.mav.command_ack_send(
            MAV_CMD_USER_1, result, 0, 0, m.get_srcSystem(), m.get_srcComponent()
        )
