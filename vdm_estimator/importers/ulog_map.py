"""PX4 topic tables -> VDMNav messages (the pyulog-independent part of the ULog importer).

A topic table is ``{field name: (N,) array}`` as ``pyulog.ULog.Data.data`` gives (vector fields
flattened as ``name[i]``); topics are keyed ``name`` (instance 0) or ``name:k``. Which topic feeds
each stream: :mod:`.ulog_select`; actuators: :mod:`.ulog_actuators`.
Timestamps are autopilot boot time [us]. GPS time comes from the GNSS
topic's ``time_utc_usec`` (UTC since 1970; GPS time = UTC + leap seconds counted from the GPS
epoch 1980-01-06, :mod:`shared.gpstime`): a straight line
``t_gps = a + b t_boot`` fitted to those pairs maps every topic to GPS time.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from shared import keys
from shared import messages as m
from shared.gpstime import unix_us_to_gps_ns
from vdm_estimator.importers.summary import ImportSummary
from vdm_estimator.importers.ulog_actuators import ActuatorMapError, MapSpec, command_table
from vdm_estimator.importers.ulog_select import (
    Table,
    Topics,
    choose_airspeed,
    choose_baro,
    choose_gps,
)
from vdm_estimator.sensor_sigma import NO_SIGMA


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


class ClockMap:
    """Boot time [us] -> GPS time [ns], fitted to the GNSS (boot, UTC) pairs."""

    def __init__(self, boot_us: np.ndarray, utc_us: np.ndarray, topic: str) -> None:
        ok = utc_us > 0
        if ok.sum() < 1:
            raise UlogMapError(f"topic {topic}: no valid time_utc_usec, cannot map to GPS time")
        self.boot_us = np.asarray(boot_us[ok], dtype=np.int64)
        self.gps_ns = unix_us_to_gps_ns(np.asarray(utc_us[ok], dtype=np.int64))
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


def airspeed(tab: Table, name: str, clock: ClockMap) -> Out:
    """airspeed_validated / airspeed -> Airspeed (finite, non-negative samples)."""
    tas = _field(tab, ("true_airspeed_m_s",), name)[1]
    for ti, v in zip(clock.gps_ns_of(tab["timestamp"]).tolist(), tas.tolist(), strict=True):
        if np.isfinite(v) and v >= 0:
            yield keys.AIRSPEED, m.Airspeed(ti, "px4", v, NO_SIGMA), ti


def baro(tab: Table, name: str, clock: ClockMap) -> Out:
    """vehicle_air_data -> Baro (AMSL height: the geoid offset goes into the baro offset)."""
    alt = _field(tab, ("baro_alt_meter",), name)[1]
    for ti, v in zip(clock.gps_ns_of(tab["timestamp"]).tolist(), alt.tolist(), strict=True):
        if np.isfinite(v):
            yield keys.BARO, m.Baro(ti, "px4", v, NO_SIGMA), ti


def commands(u_t_us: np.ndarray, u: np.ndarray, clock: ClockMap) -> Out:
    """Normalised commands (N, k) at boot times -> ControlCommandRaw (+ GPS-time ControlCommand)."""
    t = clock.gps_ns_of(u_t_us)
    for b, ti, ui in zip(
        np.asarray(u_t_us, np.int64).tolist(), t.tolist(), u.tolist(), strict=True
    ):
        row = tuple(float(x) for x in ui)
        yield keys.CC_RAW, m.ControlCommandRaw(0, "px4", b * 1000, row), ti
        yield keys.CC, m.ControlCommand(ti, "px4", row), ti


def convert(
    topics: Topics,
    params: dict[str, float],
    names: tuple[str, ...],
    overrides: tuple[MapSpec, ...] = (),
    summary: ImportSummary | None = None,
) -> Iterator[Any]:
    """All messages of a flight: (suffix, message, log time [GPS ns]); ``summary`` (if given)
    records each stream's source, the topics skipped and the actuator mapping."""
    summary = summary if summary is not None else ImportSummary()
    gname = choose_gps(topics, summary)
    if gname is None:
        raise UlogMapError("no GNSS topic with 3D fixes (sensor_gps or vehicle_gps_position)")
    gtab = topics[gname]
    clock = ClockMap(np.asarray(gtab["timestamp"]), np.asarray(gtab["time_utc_usec"]), gname)
    if "sensor_combined" not in topics:
        raise UlogMapError("no sensor_combined topic (IMU)")
    yield from _recorded(imu(topics["sensor_combined"], clock), "sensor_combined", summary)
    yield from _recorded(gnss(gname, gtab, clock), gname, summary)
    aname = choose_airspeed(topics, summary)
    if aname is not None:
        yield from _recorded(airspeed(topics[aname], aname, clock), aname, summary)
    bname = choose_baro(topics, summary)
    if bname is not None:
        yield from _recorded(baro(topics[bname], bname, clock), bname, summary)
    try:
        t, u = command_table(topics, params, names, overrides, summary)
    except ActuatorMapError as exc:
        raise UlogMapError(str(exc)) from exc
    src = ", ".join(sorted({v.split("[")[0].lstrip("-(") for v in summary.mapping.values()}))
    yield from _recorded(commands(t, u, clock), src, summary)


def _recorded(items: Out, source: str, summary: ImportSummary) -> Out:
    """Pass ``items`` through, adding one summary row per stream."""
    times: dict[str, list[int]] = {}
    for suffix, msg, t in items:
        times.setdefault(suffix, []).append(t)
        yield suffix, msg, t
    for suffix, ts in times.items():
        summary.add(suffix, source, np.asarray(ts, np.int64))
