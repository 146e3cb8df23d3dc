"""Zenoh key expressions, in one place. ``vehicle`` is the vehicle id (default ``"uav1"``).

Flight logs use the same key expressions as MCAP channel topics (``docs/log-format.md``).
"""

from __future__ import annotations

PREFIX = "vdmnav"
DEFAULT_VEHICLE = "uav1"

IMU = "sensor/imu"
GNSS_POS = "sensor/gnss/pos"
GNSS_VEL = "sensor/gnss/vel"
BARO = "sensor/baro"
AIRSPEED = "sensor/airspeed"
RPM = "sensor/rpm"
CC_RAW = "autopilot/cc/raw"  # autopilot time
CC = "autopilot/cc"  # GPS time (re-tagged by the time-sync service)
TIME_SYNC = "time/sync"  # clock-pair samples (SYSTEM_TIME / TIMESYNC)
TIME_MODEL = "time/model"  # the time-sync service's current bias / scale estimate
NAV_GIINAV = "nav/giinav"
NAV_GIINAV_INIT = "nav/giinav/init"  # VdmInit: GiiNav's hand-over state (and a queryable)
NAV_VDM = "nav/vdm"
NAV_VDM_REPLAY = "nav/vdm/replay"  # epochs recomputed by back-propagation
REFERENCE_TRUTH = "reference/truth"
REFERENCE_GNSS_POS = "reference/gnss/pos"  # every GNSS sample, outage or not (ingest)
REFERENCE_GNSS_VEL = "reference/gnss/vel"
REFERENCE_AUTOPILOT = "reference/autopilot"  # the autopilot's own EKF (ArduPilot XKF1): comparison
CMD_GNSS_OUTAGE = "cmd/gnss_outage"
CMD_REDUCE_STATE = "cmd/reduce_state"
ACK = "ack"  # ack/<service>: CommandAck, a service's answer to each command it received
STATUS = "status"  # status/<service>
ALIVE = "alive"  # alive/<service>: liveliness tokens

ALL_SENSOR_SUFFIXES = (IMU, GNSS_POS, GNSS_VEL, BARO, AIRSPEED, RPM, CC_RAW, TIME_SYNC)


def key(suffix: str, vehicle: str = DEFAULT_VEHICLE) -> str:
    """Full key expression ``vdmnav/<vehicle>/<suffix>``."""
    if not vehicle or "/" in vehicle or "*" in vehicle:
        raise ValueError(f"invalid vehicle id {vehicle!r}")
    return f"{PREFIX}/{vehicle}/{suffix}"


def status_key(service: str, vehicle: str = DEFAULT_VEHICLE) -> str:
    """Status key of one service: ``vdmnav/<vehicle>/status/<service>``."""
    return key(f"{STATUS}/{service}", vehicle)


def suffix_of(full_key: str) -> str:
    """Inverse of :func:`key`: the suffix after ``vdmnav/<vehicle>/``."""
    parts = full_key.split("/", 2)
    if len(parts) < 3 or parts[0] != PREFIX:
        raise ValueError(f"not a VDMNav key expression: {full_key!r}")
    return parts[2]
