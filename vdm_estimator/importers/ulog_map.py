"""PX4 topic tables -> VDMNav messages (the pyulog-independent part of the ULog importer).

A topic table is ``{field name: (N,) array}`` as ``pyulog.ULog.Data.data`` gives (vector fields
flattened as ``name[i]``). Timestamps are autopilot boot time [us]. GPS time comes from the GNSS
topic's ``time_utc_usec`` (UTC + 18 leap seconds, GPS epoch 1980-01-06): a straight line
``t_gps = a + b t_boot`` fitted to those pairs maps every topic to GPS time.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from shared import keys
from shared import messages as m

Table = dict[str, np.ndarray]
LEAP_S = 18  # GPS - UTC since 2017
GPS_EPOCH_UNIX_S = 315_964_800
GPS_NAMES = ("sensor_gps", "vehicle_gps_position")  # v1.14+, older
AIRSPEED_NAMES = ("airspeed_validated", "airspeed")


class UlogMapError(ValueError):
    """A ULog that lacks what the import needs (the text names topic and field)."""


def _vec(tab: Table, name: str, n: int, topic: str) -> np.ndarray:
    try:
        return np.column_stack([np.asarray(tab[f"{name}[{i}]"], dtype=float) for i in range(n)])
    except KeyError as exc:
        raise UlogMapError(f"topic {topic}: missing field {exc.args[0]!r}") from exc


def _field(tab: Table, names: tuple[str, ...], topic: str) -> tuple[str, np.ndarray]:
    for n in names:
        if n in tab:
            return n, np.asarray(tab[n], dtype=float)
    raise UlogMapError(f"topic {topic}: none of the fields {', '.join(names)}")


def pick(topics: dict[str, Table], names: tuple[str, ...]) -> tuple[str, Table] | None:
    """The first of ``names`` present (PX4 renamed topics across versions)."""
    for n in names:
        if n in topics and len(topics[n].get("timestamp", ())):
            return n, topics[n]
    return None


class ClockMap:
    """Boot time [us] -> GPS time [ns], fitted to the GNSS (boot, UTC) pairs."""

    def __init__(self, boot_us: np.ndarray, utc_us: np.ndarray, topic: str) -> None:
        ok = utc_us > 0
        if ok.sum() < 1:
            raise UlogMapError(f"topic {topic}: no valid time_utc_usec, cannot map to GPS time")
        self.boot_us = np.asarray(boot_us[ok], dtype=np.int64)
        gps_ns = np.asarray(utc_us[ok], dtype=np.int64) + (LEAP_S - GPS_EPOCH_UNIX_S) * 10**6
        self.gps_ns = gps_ns * 1000
        x = (self.boot_us - self.boot_us[0]).astype(float)
        y = (self.gps_ns - self.boot_us * 1000).astype(float)  # offset, nearly constant
        if x[-1] - x[0] > 10e6 and len(x) > 2:
            slope, icpt = np.polyfit(x, y, 1)
        else:
            slope, icpt = 0.0, float(np.median(y))
        self._slope, self._icpt = float(slope), float(icpt)

    def gps_ns_of(self, boot_us: np.ndarray) -> np.ndarray:
        """(N,) int64 GPS ns of boot times [us]."""
        b = np.asarray(boot_us, dtype=np.int64)
        off = self._icpt + self._slope * (b - self.boot_us[0]).astype(float)
        return b * 1000 + np.round(off).astype(np.int64)


Out = Iterator[tuple[str, m.Message, int]]


def imu(tab: Table, clock: ClockMap) -> Out:
    """sensor_combined -> ImuSample."""
    topic = "sensor_combined"
    g = _vec(tab, "gyro_rad", 3, topic)
    a = _vec(tab, "accelerometer_m_s2", 3, topic)
    t = clock.gps_ns_of(tab["timestamp"])
    if "gyro_integral_dt" in tab:
        dt = np.asarray(tab["gyro_integral_dt"], dtype=float) * 1e-6
    else:
        dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 4_000_000)) * 1e-9
    for ti, ai, gi, d in zip(t.tolist(), a.tolist(), g.tolist(), dt.tolist(), strict=True):
        yield keys.IMU, m.ImuSample(ti, "px4", tuple(ai), tuple(gi), d), ti  # type: ignore[arg-type]


def gnss(name: str, tab: Table, clock: ClockMap) -> Out:
    """sensor_gps / vehicle_gps_position -> GnssPos, GnssVel, TimeSync (only fixes >= 3D)."""
    if "latitude_deg" in tab:
        lat, lon = np.asarray(tab["latitude_deg"], float), np.asarray(tab["longitude_deg"], float)
    else:
        lat, lon = np.asarray(tab["lat"], float) * 1e-7, np.asarray(tab["lon"], float) * 1e-7
    hname, h = _field(tab, ("altitude_ellipsoid_m", "alt_ellipsoid"), name)
    if hname == "alt_ellipsoid":
        h = h * 1e-3
    vel = np.column_stack([_field(tab, (f"vel_{a}_m_s",), name)[1] for a in "ned"])
    eph = _field(tab, ("eph",), name)[1]
    epv = _field(tab, ("epv",), name)[1]
    sv = _field(tab, ("s_variance_m_s",), name)[1]
    fix = np.asarray(tab.get("fix_type", np.full(len(lat), 3)))
    t = clock.gps_ns_of(tab["timestamp"])
    for i in np.nonzero(fix >= 3)[0].tolist():
        lla = (float(np.radians(lat[i])), float(np.radians(lon[i])), float(h[i]))
        sp = (max(eph[i], 0.01), max(eph[i], 0.01), max(epv[i], 0.01))
        s = max(float(sv[i]), 0.01)
        yield keys.GNSS_POS, m.GnssPos(t[i].item(), "px4", lla, sp), t[i].item()
        yield (
            keys.GNSS_VEL,
            m.GnssVel(t[i].item(), "px4", tuple(vel[i].tolist()), (s, s, s)),
            t[i].item(),
        )  # type: ignore[arg-type]
    for b, g in zip(clock.boot_us.tolist(), clock.gps_ns.tolist(), strict=True):
        yield keys.TIME_SYNC, m.TimeSync(g, "px4", b * 1000), g


def air(topics: dict[str, Table], clock: ClockMap) -> Out:
    """airspeed_validated / airspeed -> Airspeed; vehicle_air_data -> Baro (AMSL height)."""
    got = pick(topics, AIRSPEED_NAMES)
    if got is not None:
        name, tab = got
        tas = _field(tab, ("true_airspeed_m_s",), name)[1]
        for ti, v in zip(clock.gps_ns_of(tab["timestamp"]).tolist(), tas.tolist(), strict=True):
            if np.isfinite(v) and v >= 0:
                yield keys.AIRSPEED, m.Airspeed(ti, "px4", v, 0.5), ti
    baro = pick(topics, ("vehicle_air_data",))
    if baro is not None:
        tab = baro[1]
        alt = _field(tab, ("baro_alt_meter",), "vehicle_air_data")[1]
        for ti, v in zip(clock.gps_ns_of(tab["timestamp"]).tolist(), alt.tolist(), strict=True):
            if np.isfinite(v):
                yield keys.BARO, m.Baro(ti, "px4", v, 1.0), ti


def commands(u_t_us: np.ndarray, u: np.ndarray, clock: ClockMap) -> Out:
    """Normalised commands (N, k) at boot times -> ControlCommandRaw (+ GPS-time ControlCommand)."""
    t = clock.gps_ns_of(u_t_us)
    for b, ti, ui in zip(
        np.asarray(u_t_us, np.int64).tolist(), t.tolist(), u.tolist(), strict=True
    ):
        row = tuple(float(x) for x in ui)
        yield keys.CC_RAW, m.ControlCommandRaw(0, "px4", b * 1000, row), ti
        yield keys.CC, m.ControlCommand(ti, "px4", row), ti


def _hold(t_src: np.ndarray, v: np.ndarray, t: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(t_src, t, side="right") - 1, 0, len(t_src) - 1)
    return v[i]


def command_table(
    topics: dict[str, Table], n_act: int, servo_map: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray, str]:
    """(boot times [us] (N,), commands (N, n_act), source topic) in the platform's ``u`` order:
    throttle first, then surfaces. v1.14+: actuator_motors[0] + actuator_servos[servo_map];
    older: actuator_controls_0 (throttle = control[3], surfaces = control[servo_map]);
    last resort: actuator_outputs PWM (throttle (pwm-1000)/1000, surfaces (pwm-1500)/500,
    outputs 0 = throttle, 1.. = surfaces in ``servo_map`` order)."""
    servos, motors = topics.get("actuator_servos"), topics.get("actuator_motors")
    if servos is not None and motors is not None and len(servos.get("timestamp", ())):
        t = np.asarray(servos["timestamp"], np.int64)
        s = _vec(servos, "control", max(servo_map) + 1, "actuator_servos")[:, list(servo_map)]
        thr = _vec(motors, "control", 1, "actuator_motors")[:, 0]
        thr = _hold(np.asarray(motors["timestamp"], np.int64), thr, t)
        src = "actuator_servos+actuator_motors"
    elif "actuator_controls_0" in topics:
        tab = topics["actuator_controls_0"]
        t = np.asarray(tab["timestamp"], np.int64)
        c = _vec(tab, "control", 8, "actuator_controls_0")
        thr, s, src = c[:, 3], c[:, list(servo_map)], "actuator_controls_0"
    elif "actuator_outputs" in topics:
        tab = topics["actuator_outputs"]
        t = np.asarray(tab["timestamp"], np.int64)
        o = _vec(tab, "output", max(servo_map) + 2, "actuator_outputs")
        thr, s = (o[:, 0] - 1000.0) / 1000.0, (o[:, [i + 1 for i in servo_map]] - 1500.0) / 500.0
        src = "actuator_outputs"
    else:
        raise UlogMapError(
            "no actuator topic (actuator_servos/actuator_motors, "
            "actuator_controls_0 or actuator_outputs)"
        )
    u = np.column_stack([np.clip(thr, 0.0, 1.0), np.clip(s, -1.0, 1.0)])[:, :n_act]
    ok = np.all(np.isfinite(u), axis=1)
    return t[ok], u[ok], src


def convert(topics: dict[str, Table], n_act: int, servo_map: tuple[int, ...]) -> Iterator[Any]:
    """All messages of a flight: (suffix, message, log time [GPS ns])."""
    g = pick(topics, GPS_NAMES)
    if g is None:
        raise UlogMapError("no GNSS topic (sensor_gps or vehicle_gps_position)")
    name, gtab = g
    clock = ClockMap(np.asarray(gtab["timestamp"]), np.asarray(gtab["time_utc_usec"]), name)
    if "sensor_combined" not in topics:
        raise UlogMapError("no sensor_combined topic (IMU)")
    yield from imu(topics["sensor_combined"], clock)
    yield from gnss(name, gtab, clock)
    yield from air(topics, clock)
    t, u, _ = command_table(topics, n_act, servo_map)
    yield from commands(t, u, clock)
