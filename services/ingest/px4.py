"""PX4 MAVLink messages -> VDMNav messages (pure conversions, no I/O).

Autopilot stamps (``time_usec`` / ``time_boot_ms``) are autopilot time; sensors are re-stamped in
GPS time with a :class:`~services.time_sync.rls.ClockModel` fed by the same clock pairs that ingest
publishes on ``time/sync``. Conventions: HIGHRES_IMU / SCALED_IMU accelerations are specific force
in body FRD (m/s^2; SCALED_IMU in milli-g), rates rad/s (SCALED_IMU mrad/s); GPS_RAW_INT gives
lat/lon [degE7], height [mm] (ellipsoidal when ``alt_ellipsoid`` is set, else MSL plus the geoid
undulation, :mod:`shared.geoid`), horizontal speed and course only (vertical velocity published as 0
with a 5 m/s sigma); servo PWM is normalised as throttle ``(pwm-1000)/1000`` and surfaces
``(pwm-1500)/500``. Air data: HIGHRES_IMU's pressure fields (those its ``fields_updated`` marks) and
SCALED_PRESSURE (hPa) give a baro (the pressure altitude, ISA on the 1013.25 hPa datum: its offset
from the ellipsoidal height is the VDM's baro offset state) and, from the differential pressure, a
true airspeed ``sqrt(2 dp / rho)`` with ``rho`` the ISA density at the pressure altitude (the
messages' temperatures are the sensors' own, not the air's; 10 K off would move the airspeed by 1.7
%, inside what the pitot check validates). VFR_HUD carries no time stamp and is not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from shared.atmosphere import isa_density, pressure_altitude
from shared.geoid import amsl_to_ellipsoidal
from shared.gpstime import unix_us_to_gps_ns
from shared.messages import Airspeed, Baro, GnssPos, GnssVel, ImuSample
from vdm_estimator.sensor_sigma import NO_SIGMA  # the messages carry none: the config's applies

MILLI_G = 9.80665e-3
UNIX_EPOCH_US_MIN = 10**15  # anything larger is a UNIX-epoch stamp, not time since boot
SOURCE = "px4"
#: HIGHRES_IMU ``fields_updated`` bits (MAVLink HIGHRES_IMU_UPDATED_FLAGS)
ABS_PRESSURE, DIFF_PRESSURE, PRESSURE_ALT = 0x200, 0x400, 0x800
HPA = 100.0  # Pa per hPa

# TP2 (conventional) on PX4's default fixed-wing outputs: 1 aileron, 2 elevator, 3 throttle,
# 4 rudder. Entries: (1-based channel, "throttle" | "surface"); order = the platform's u.
DEFAULT_SERVO_MAP: tuple[tuple[int, str], ...] = (
    (3, "throttle"),
    (1, "surface"),
    (2, "surface"),
    (4, "surface"),
)


def parse_servo_map(text: str) -> tuple[tuple[int, str], ...]:
    """``"3:throttle,1:surface,..."`` -> servo map (order = command vector order)."""
    out = []
    for item in text.split(","):
        ch, _, kind = item.partition(":")
        if not ch.strip().isdigit() or kind not in ("throttle", "surface"):
            raise ValueError(f"servo map entry {item!r}: expected CHANNEL:throttle|surface")
        if not 1 <= int(ch) <= 16:
            raise ValueError(f"servo map entry {item!r}: channel must be 1..16")
        out.append((int(ch), kind))
    return tuple(out)


def normalise_pwm(pwm: float, kind: str) -> float:
    """PWM [us] -> throttle in [0, 1] or surface in [-1, 1] (clipped)."""
    if kind == "throttle":
        return min(max((pwm - 1000.0) / 1000.0, 0.0), 1.0)
    return min(max((pwm - 1500.0) / 500.0, -1.0), 1.0)


def servo_u(msg: Any, servo_map: tuple[tuple[int, str], ...]) -> tuple[float, ...]:
    """Command vector from SERVO_OUTPUT_RAW."""
    return tuple(normalise_pwm(float(getattr(msg, f"servo{ch}_raw")), k) for ch, k in servo_map)


def actuator_u(msg: Any, servo_map: tuple[tuple[int, str], ...]) -> tuple[float, ...]:
    """Command vector from ACTUATOR_OUTPUT_STATUS (PWM when > 100, else already normalised)."""
    vals = [float(v) for v in msg.actuator]
    out = []
    for ch, kind in servo_map:
        v = vals[ch - 1]
        out.append(normalise_pwm(v, kind) if v > 100.0 else v)
    return tuple(out)


@dataclass
class Unwrapper:
    """Unwraps 32-bit microsecond stamps (SERVO_OUTPUT_RAW wraps every 71.6 min) against the
    latest full 64-bit autopilot time seen."""

    latest_us: int = 0

    def see(self, t_us: int) -> None:
        """Record a full 64-bit stamp [us]."""
        self.latest_us = max(self.latest_us, t_us)

    def unwrap(self, t32_us: int) -> int:
        """The 64-bit stamp nearest to the latest one with these low 32 bits."""
        base = self.latest_us - (self.latest_us % 2**32)
        cands = (base - 2**32 + t32_us, base + t32_us, base + 2**32 + t32_us)
        return min(cands, key=lambda c: abs(c - self.latest_us)) if self.latest_us else t32_us


def imu_highres(msg: Any, t_ns: int, dt_s: float) -> ImuSample:
    """HIGHRES_IMU -> :class:`ImuSample` stamped ``t_ns`` (GPS)."""
    f = (float(msg.xacc), float(msg.yacc), float(msg.zacc))
    w = (float(msg.xgyro), float(msg.ygyro), float(msg.zgyro))
    return ImuSample(t_ns=t_ns, source=SOURCE, f_b=f, omega_b=w, dt_s=dt_s)


def imu_scaled(msg: Any, t_ns: int, dt_s: float) -> ImuSample:
    """SCALED_IMU (milli-g, mrad/s) -> :class:`ImuSample`."""
    f = (msg.xacc * MILLI_G, msg.yacc * MILLI_G, msg.zacc * MILLI_G)
    w = (msg.xgyro * 1e-3, msg.ygyro * 1e-3, msg.zgyro * 1e-3)
    return ImuSample(t_ns=t_ns, source=SOURCE, f_b=f, omega_b=w, dt_s=dt_s)


def gnss(msg: Any, t_ns: int) -> tuple[GnssPos, GnssVel] | None:
    """GPS_RAW_INT -> (position, velocity); None without a 3D fix (fix_type < 3)."""
    if msg.fix_type < 3:
        return None
    lat, lon = math.radians(msg.lat * 1e-7), math.radians(msg.lon * 1e-7)
    if getattr(msg, "alt_ellipsoid", 0):
        h = msg.alt_ellipsoid * 1e-3
    else:  # AMSL (MAVLink 1, or no ellipsoidal height): add the geoid undulation
        h = amsl_to_ellipsoidal(msg.alt * 1e-3, lat, lon)
    h_sig = msg.h_acc * 1e-3 if getattr(msg, "h_acc", 0) else 2.5
    v_sig = msg.v_acc * 1e-3 if getattr(msg, "v_acc", 0) else 2 * h_sig
    speed = msg.vel * 1e-2 if msg.vel != 65535 else 0.0
    cog = math.radians(msg.cog * 1e-2) if msg.cog != 65535 else 0.0
    s_vel = msg.vel_acc * 1e-3 if getattr(msg, "vel_acc", 0) else 0.5
    pos = GnssPos(t_ns, SOURCE, (lat, lon, h), (h_sig, h_sig, v_sig))
    vel = GnssVel(
        t_ns, SOURCE, (speed * math.cos(cog), speed * math.sin(cog), 0.0), (s_vel, s_vel, 5.0)
    )
    return pos, vel


def system_time_pair(msg: Any) -> tuple[int, int] | None:
    """SYSTEM_TIME -> (t_ap_ns, t_gps_ns); None while the autopilot has no UTC.
    ``time_unix_usec`` is UTC since 1970; GPS time counts from 1980-01-06 (:mod:`shared.gpstime`).
    """
    if msg.time_unix_usec < UNIX_EPOCH_US_MIN:
        return None
    return int(msg.time_boot_ms) * 1_000_000, unix_us_to_gps_ns(int(msg.time_unix_usec))


AirData = tuple[Baro | None, Airspeed | None]


def _air(t_ns: int, h: float | None, dp_hpa: float | None) -> AirData:
    if h is None or not math.isfinite(h):
        return None, None
    baro = Baro(t_ns, SOURCE, h, NO_SIGMA)
    if dp_hpa is None or not math.isfinite(dp_hpa):
        return baro, None
    tas = math.sqrt(2.0 * max(dp_hpa, 0.0) * HPA / isa_density(h))
    return baro, Airspeed(t_ns, SOURCE, tas, NO_SIGMA)


def highres_air(msg: Any, t_ns: int) -> AirData:
    """HIGHRES_IMU's pressure fields -> (baro, airspeed), each None where not updated."""
    upd = int(getattr(msg, "fields_updated", 0))
    h: float | None = None
    if upd & PRESSURE_ALT:
        h = float(msg.pressure_alt)
    elif upd & ABS_PRESSURE and msg.abs_pressure > 0:
        h = pressure_altitude(float(msg.abs_pressure) * HPA)
    dp = float(msg.diff_pressure) if upd & DIFF_PRESSURE else None
    return _air(t_ns, h, dp)


def scaled_pressure_air(msg: Any, t_ns: int) -> AirData:
    """SCALED_PRESSURE (hPa) -> (baro, airspeed); a differential pressure of exactly 0 is an
    autopilot without a pitot (no airspeed)."""
    if not msg.press_abs > 0:
        return None, None
    dp = float(msg.press_diff)
    return _air(t_ns, pressure_altitude(float(msg.press_abs) * HPA), dp if dp != 0.0 else None)
