"""MAVLink to QGroundControl: the VDM solution as a second vehicle; MAV_CMD_USER_1 -> outage.

The bridge speaks as system ``sysid`` component 1: HEARTBEAT once a second (fixed wing,
generic autopilot, active), GLOBAL_POSITION_INT and ATTITUDE for each VDM solution (at most
``rate_hz``). A COMMAND_LONG ``MAV_CMD_USER_1`` (31010) addressed to ``sysid`` becomes a
:class:`GnssOutageCommand` on ``cmd/gnss_outage``: ``param1`` 1 = start, 0 = stop; ``param2`` =
duration [s] (0 = until stopped). It is acknowledged with COMMAND_ACK (ACCEPTED, or DENIED
for a negative duration).

Only commands addressed to our own system id are obeyed (a broadcast, target 0, is not a
command to this vehicle); others are counted (``qgc_wrong_target``). With a signing key
(``signing_key``: :func:`load_signing_key`) the link uses MAVLink 2 signing: every message
sent is signed and an incoming message that is unsigned or badly signed is dropped by
pymavlink and counted (``qgc_bad_signature``); QGroundControl must be set up with the same key.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shared import keys
from shared.messages import GnssOutageCommand, NavSolution
from shared.rotations import euler_from_quat
from shared.service import gps_now_ns

os.environ.setdefault("MAVLINK20", "1")  # pymavlink reads this at import
from pymavlink import mavutil  # noqa: E402

if TYPE_CHECKING:
    from shared.service import Service

MAV_CMD_USER_1 = 31010
_BAD = object()  # a packet pymavlink could not parse
HEARTBEAT_PERIOD_S = 1.0


def load_signing_key(path: str | Path) -> bytes:
    """The 32-byte MAVLink 2 signing key in a file: 64 hex digits, or else a passphrase whose
    SHA-256 is the key (as MAVProxy's ``signing setup`` derives it). Raises naming the file."""
    p = Path(path)
    try:
        text = p.read_text().strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"qgc signing key {p}: cannot read ({exc})") from exc
    if not text:
        raise ValueError(f"qgc signing key {p}: empty")
    if re.fullmatch(r"[0-9a-fA-F]{64}", text):
        return bytes.fromhex(text)
    return hashlib.sha256(text.encode()).digest()


class QgcLink:
    """One MAVLink UDP link to QGroundControl (e.g. ``udpout:127.0.0.1:14550``)."""

    def __init__(
        self, url: str, sysid: int = 42, rate_hz: float = 10.0, signing_key: bytes | None = None
    ) -> None:
        if not 1 <= sysid <= 255:
            raise ValueError(f"qgc sysid must be 1..255, got {sysid}")
        if signing_key is not None and len(signing_key) != 32:
            raise ValueError(f"qgc signing key must be 32 bytes, got {len(signing_key)}")
        self.sysid = sysid
        self.conn: Any = mavutil.mavlink_connection(
            url, source_system=sysid, source_component=1, dialect="common"
        )
        self.signed = signing_key is not None
        if signing_key is not None:
            # no allow_unsigned_callback: unsigned and badly signed messages are refused
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.min_period_s = 1.0 / rate_hz
        self.last_sent = 0.0
        self.next_heartbeat = 0.0
        self.t_start = time.monotonic()
        self.h0: float | None = None
        self.commands = 0

    def close(self) -> None:
        """Close the socket."""
        self.conn.close()

    def _boot_ms(self) -> int:
        return int((time.monotonic() - self.t_start) * 1000) & 0xFFFFFFFF

    def send_solution(self, msg: NavSolution) -> None:
        """GLOBAL_POSITION_INT and ATTITUDE of one solution (rate-limited)."""
        now = time.monotonic()
        if now - self.last_sent < self.min_period_s:
            return
        self.last_sent = now
        lat, lon, h = msg.lla
        if self.h0 is None:
            self.h0 = h
        vn, ve, vd = msg.v_n
        roll, pitch, yaw = (float(a) for a in euler_from_quat(np.asarray(msg.q_nb)))
        hdg = int(round(math.degrees(yaw) % 360.0 * 100)) % 36000
        self.conn.mav.global_position_int_send(
            self._boot_ms(),
            int(round(math.degrees(lat) * 1e7)),
            int(round(math.degrees(lon) * 1e7)),
            int(round(h * 1000)),
            int(round((h - self.h0) * 1000)),
            int(round(vn * 100)),
            int(round(ve * 100)),
            int(round(vd * 100)),
            hdg,
        )
        self.conn.mav.attitude_send(self._boot_ms(), roll, pitch, yaw, 0.0, 0.0, 0.0)

    def poll(self, svc: Service) -> None:
        """Heartbeat when due; turn incoming MAV_CMD_USER_1 into outage commands."""
        now = time.monotonic()
        if now >= self.next_heartbeat:
            self.next_heartbeat = now + HEARTBEAT_PERIOD_S
            self.conn.mav.heartbeat_send(
                mavutil.mavlink.MAV_TYPE_FIXED_WING,
                mavutil.mavlink.MAV_AUTOPILOT_GENERIC,
                mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                0,
                mavutil.mavlink.MAV_STATE_ACTIVE,
            )
        while (m := self._recv(svc)) is not None:
            if m.get_type() != "COMMAND_LONG" or m.command != MAV_CMD_USER_1:
                continue
            if m.target_system != self.sysid or m.target_component not in (0, 1):
                svc.count("qgc_wrong_target")
                continue
            self.on_user_1(m, svc)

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
