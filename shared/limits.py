"""Plausibility limits of decoded samples: what a sensor or an autopilot can physically send.

A decoded message is well formed (``shared.messages`` checks types and finiteness) but may still
be absurd: an accelerometer reading of 1e300 m/s^2, a GNSS 1-sigma of 0 (a filter that squares it
gets R = 0), a command vector with 12 actuators for a platform that has 4. :func:`check` names
the first violated limit; services count it with that reason (``shared.service``).

Limits come from the platform YAML (:func:`load_limits`), optional keys under ``sensors.imu``:

- ``accel_full_scale`` [m/s^2] and ``gyro_full_scale`` [rad/s]: the IMU's measuring range
  (default 10 g and 400 deg/s, a STIM318's);

and the number of actuators (the length of ``actuators``). The other limits are physical bounds
of a small fixed-wing drone (defaults of :class:`SampleLimits`, SI units).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from shared.messages import (
    Airspeed,
    Baro,
    ControlCommand,
    ControlCommandRaw,
    GnssPos,
    GnssVel,
    ImuSample,
    Message,
    Rpm,
)

G0 = 9.80665

#: reason names (also the status counter names)
OUT_OF_RANGE = "out_of_range"
BAD_SIGMA = "bad_sigma"
BAD_ACTUATORS = "bad_actuators"


@dataclass(frozen=True)
class SampleLimits:
    """Limits checked at decode. Ranges are inclusive; ``n_actuators`` None = any length."""

    accel_full_scale: float = 10.0 * G0  #: [m/s^2] per axis
    gyro_full_scale: float = math.radians(400.0)  #: [rad/s] per axis
    imu_dt_max_s: float = 1.0  #: longest IMU averaging interval [s]
    height_m: tuple[float, float] = (-1000.0, 30_000.0)  #: GNSS / baro height [m]
    speed_max_mps: float = 150.0  #: GNSS velocity per axis, airspeed [m/s]
    sigma_max: float = 1.0e4  #: largest 1-sigma accepted [m, m/s]
    rpm_max: float = 100_000.0  #: propeller speed [rev/min]
    command_abs_max: float = 2.0  #: normalised command (throttle [0,1], surfaces [-1,1])
    n_actuators: int | None = None


def _over(values: tuple[float, ...], limit: float) -> bool:
    return any(abs(v) > limit for v in values)


def _sigmas_bad(sig: tuple[float, ...], hi: float) -> bool:
    """All zero is "the receiver gave none" (the config's sigma applies,
    ``vdm_estimator/sensor_sigma.py``); otherwise every component in (0, hi]."""
    if all(s == 0.0 for s in sig):
        return False
    return any(not 0.0 < s <= hi for s in sig)


def check(msg: Message, lim: SampleLimits) -> tuple[str, str] | None:
    """The first limit ``msg`` violates as ``(reason, detail)``, or None if plausible."""
    if isinstance(msg, ImuSample):
        if _over(msg.f_b, lim.accel_full_scale):
            return OUT_OF_RANGE, f"imu f_b {msg.f_b} beyond +-{lim.accel_full_scale:g} m/s^2"
        if _over(msg.omega_b, lim.gyro_full_scale):
            return OUT_OF_RANGE, f"imu omega_b {msg.omega_b} beyond +-{lim.gyro_full_scale:g}"
        if not 0.0 <= msg.dt_s <= lim.imu_dt_max_s:
            return OUT_OF_RANGE, f"imu dt_s {msg.dt_s} not in [0, {lim.imu_dt_max_s}]"
    elif isinstance(msg, GnssPos):
        lat, lon, h = msg.lla
        if abs(lat) > math.pi / 2 or abs(lon) > math.pi or not _in(h, lim.height_m):
            return OUT_OF_RANGE, f"gnss_pos lla {msg.lla} outside the Earth's range"
        if _sigmas_bad(msg.sigma_ned, lim.sigma_max):
            return BAD_SIGMA, f"gnss_pos sigma_ned {msg.sigma_ned} not in (0, {lim.sigma_max:g}]"
    elif isinstance(msg, GnssVel):
        if _over(msg.v_n, lim.speed_max_mps):
            return OUT_OF_RANGE, f"gnss_vel v_n {msg.v_n} beyond +-{lim.speed_max_mps:g} m/s"
        if _sigmas_bad(msg.sigma_n, lim.sigma_max):
            return BAD_SIGMA, f"gnss_vel sigma_n {msg.sigma_n} not in (0, {lim.sigma_max:g}]"
    elif isinstance(msg, Baro):
        if not _in(msg.h_m, lim.height_m):
            return OUT_OF_RANGE, f"baro h_m {msg.h_m} outside {lim.height_m}"
        if not 0.0 <= msg.sigma_m <= lim.sigma_max:
            return BAD_SIGMA, f"baro sigma_m {msg.sigma_m}"
    elif isinstance(msg, Airspeed):
        if not 0.0 <= msg.tas_mps <= lim.speed_max_mps:
            return OUT_OF_RANGE, f"airspeed {msg.tas_mps} not in [0, {lim.speed_max_mps:g}]"
        if not 0.0 <= msg.sigma_mps <= lim.sigma_max:
            return BAD_SIGMA, f"airspeed sigma_mps {msg.sigma_mps}"
    elif isinstance(msg, Rpm):
        if not 0.0 <= msg.rpm <= lim.rpm_max:
            return OUT_OF_RANGE, f"rpm {msg.rpm} not in [0, {lim.rpm_max:g}]"
        if not 0.0 <= msg.sigma_rpm <= lim.rpm_max:
            return BAD_SIGMA, f"rpm sigma_rpm {msg.sigma_rpm}"
    elif isinstance(msg, ControlCommand | ControlCommandRaw):
        n = lim.n_actuators
        if n is not None and len(msg.u) != n:
            return BAD_ACTUATORS, f"{msg.KIND} has {len(msg.u)} actuators, the platform {n}"
        if _over(msg.u, lim.command_abs_max):
            return OUT_OF_RANGE, f"{msg.KIND} u {msg.u} beyond +-{lim.command_abs_max:g}"
    return None


def _in(x: float, bounds: tuple[float, float]) -> bool:
    return bounds[0] <= x <= bounds[1]


def _leaf(node: Any, key: str, where: str) -> float | None:
    if not isinstance(node, dict) or key not in node:
        return None
    leaf = node[key]
    v = leaf.get("value") if isinstance(leaf, dict) else None
    if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
        raise ValueError(f"{where}.{key}: expected a mapping with a positive 'value'")
    return float(v)


def limits_from_yaml(doc: Any, where: str = "<memory>") -> SampleLimits:
    """Limits of a parsed platform YAML (defaults where its optional keys are absent)."""
    if not isinstance(doc, dict):
        return SampleLimits()
    imu = (doc.get("sensors") or {}).get("imu") or {}
    d = SampleLimits()
    acc = _leaf(imu, "accel_full_scale", f"{where}: sensors.imu")
    gyr = _leaf(imu, "gyro_full_scale", f"{where}: sensors.imu")
    acts = doc.get("actuators")
    return SampleLimits(
        accel_full_scale=d.accel_full_scale if acc is None else acc,
        gyro_full_scale=d.gyro_full_scale if gyr is None else gyr,
        n_actuators=len(acts) if isinstance(acts, list) and acts else None,
    )


def load_limits(path: str | Path) -> SampleLimits:
    """Limits of the platform YAML at ``path`` (a resolved file path)."""
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{p}: cannot read the platform limits: {exc}") from exc
    return limits_from_yaml(doc, str(p))
