"""Answers to what QGroundControl asks a vehicle it connects to, so it does not stall.

Only requests addressed to our system id (component 0 or 1) reach these functions
(:meth:`services.gcs_bridge.qgc.QgcLink.poll` counts the others ``qgc_wrong_target``).

- PARAM_REQUEST_LIST: every read-only parameter of :func:`param_table` as PARAM_VALUE
  (REAL32, ``param_count`` = their number); PARAM_REQUEST_READ: the one asked for (by index,
  or by id when the index is -1; unknown ones are not answered, as the protocol says);
  PARAM_SET: refused by answering the unchanged value (counted ``qgc_param_set_refused``).
- MISSION_REQUEST_LIST (QGroundControl downloads mission, fence and rally points on
  connecting): MISSION_COUNT 0 of the asked mission type, so the download ends at once.
- COMMAND_LONG, each answered with COMMAND_ACK first:
  ``MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES`` (520) and ``MAV_CMD_REQUEST_MESSAGE`` (512) for
  AUTOPILOT_VERSION (148): ACCEPTED, then AUTOPILOT_VERSION (MAVLink 2 and float parameters;
  the package version as ``flight_sw_version``); ``MAV_CMD_GET_HOME_POSITION`` (410) and
  ``MAV_CMD_REQUEST_MESSAGE`` for HOME_POSITION (242): ACCEPTED then HOME_POSITION, or
  TEMPORARILY_REJECTED while no home is known; REQUEST_MESSAGE for another message and any
  other command: UNSUPPORTED (``MAV_CMD_USER_1`` is :mod:`services.gcs_bridge.qgc`'s own).
"""

from __future__ import annotations

from importlib import metadata
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mav

if TYPE_CHECKING:
    from services.gcs_bridge.qgc import QgcLink
    from shared.service import Service

CAPABILITIES = mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
RELEASE = 255  # FIRMWARE_VERSION_TYPE_OFFICIAL, the low byte of flight_sw_version


def param_table(link: QgcLink) -> list[tuple[str, float]]:
    """The read-only parameters (id of at most 16 characters, value) the link reports."""
    return [
        ("VDM_SYSID", float(link.sysid)),
        ("VDM_RATE_HZ", round(1.0 / link.min_period_s, 3)),
        ("VDM_SIGNED", 1.0 if link.signed else 0.0),
    ]


def sw_version() -> int:
    """``flight_sw_version``: major, minor, patch, type bytes of the installed package."""
    try:
        parts = [int(p) for p in metadata.version("vdmnav").split(".")[:3]]
    except (metadata.PackageNotFoundError, ValueError):
        parts = [0, 0, 0]
    major, minor, patch = (parts + [0, 0, 0])[:3]
    return (major & 0xFF) << 24 | (minor & 0xFF) << 16 | (patch & 0xFF) << 8 | RELEASE


def _send_param(link: QgcLink, table: list[tuple[str, float]], i: int) -> None:
    name, value = table[i]
    link.conn.mav.param_value_send(name.encode(), value, mav.MAV_PARAM_TYPE_REAL32, len(table), i)


def _param_id(m: Any) -> str:
    pid = m.param_id
    return (pid.decode(errors="replace") if isinstance(pid, bytes) else str(pid)).rstrip("\0")


def answer_param(link: QgcLink, m: Any, svc: Service) -> None:
    """PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET addressed to us."""
    table = param_table(link)
    kind = m.get_type()
    if kind == "PARAM_REQUEST_LIST":
        for i in range(len(table)):
            _send_param(link, table, i)
        return
    names = [n for n, _ in table]
    if kind == "PARAM_REQUEST_READ" and 0 <= m.param_index < len(table):
        _send_param(link, table, m.param_index)
    elif (kind == "PARAM_SET" or m.param_index == -1) and _param_id(m) in names:
        _send_param(link, table, names.index(_param_id(m)))
    if kind == "PARAM_SET":
        svc.count("qgc_param_set_refused")


def answer_mission_list(link: QgcLink, m: Any) -> None:
    """MISSION_REQUEST_LIST addressed to us: we hold no mission, fence or rally points."""
    link.conn.mav.mission_count_send(
        m.get_srcSystem(), m.get_srcComponent(), 0, int(getattr(m, "mission_type", 0))
    )


def answer_command(link: QgcLink, m: Any) -> None:
    """A COMMAND_LONG addressed to us other than ``MAV_CMD_USER_1``: ack, then the answer."""
    cmd = int(m.command)
    wanted = int(m.param1) if cmd == mav.MAV_CMD_REQUEST_MESSAGE else None
    if cmd == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES or wanted == 148:
        _ack(link, m, mav.MAV_RESULT_ACCEPTED)
        link.conn.mav.autopilot_version_send(
            CAPABILITIES, sw_version(), 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, link.sysid
        )
    elif cmd == mav.MAV_CMD_GET_HOME_POSITION or wanted == 242:
        if link.home is None:
            _ack(link, m, mav.MAV_RESULT_TEMPORARILY_REJECTED)
        else:
            _ack(link, m, mav.MAV_RESULT_ACCEPTED)
            link.send_home()
    else:
        _ack(link, m, mav.MAV_RESULT_UNSUPPORTED)


def _ack(link: QgcLink, m: Any, result: int) -> None:
    link.conn.mav.command_ack_send(
        int(m.command), result, 0, 0, m.get_srcSystem(), m.get_srcComponent()
    )
