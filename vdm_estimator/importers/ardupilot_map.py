"""ArduPilot record tables (:mod:`.ardupilot_read`) -> VDMNav messages.

Servo outputs ``RCOU.Cn`` (PWM us) are mapped through ``SERVOn_FUNCTION`` (70 throttle,
4 aileron, 19 elevator, 21 rudder, 77/78 left/right elevon; 33-40 are multicopter motors) and
normalised with ``SERVOn_MIN/MAX/TRIM/REVERSED``: throttle ``(pwm - MIN) / (MAX - MIN)``,
surfaces ``(pwm - TRIM) / (MAX - TRIM)`` above trim, ``/ (TRIM - MIN)`` below, negated when
reversed; outputs sharing a function are averaged. ArduPilot's senses (positive roll right,
pitch up, yaw right; elevons positive trailing edge up) become ``docs/conventions.md``'s:
aileron kept, elevator, rudder and elevons negated.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from shared import keys
from shared import messages as m
from shared.earth import ned_to_lla
from shared.geoid import amsl_to_ellipsoidal
from shared.gpstime import gps_ns_to_unix_us, week_ms_to_gps_ns
from shared.rotations import quat_from_euler
from vdm_estimator.importers.ardupilot_read import ApLog, Table
from vdm_estimator.importers.summary import ImportSummary
from vdm_estimator.importers.ulog_actuators import MapSpec
from vdm_estimator.importers.ulog_map import ClockMap

Out = Iterator[tuple[str, m.Message, int]]
FUNCTIONS = {
    70: "throttle",
    4: "aileron",
    19: "elevator",
    21: "rudder",
    77: "elevon_left",
    78: "elevon_right",
}
SENSE = {
    "throttle": 1.0,
    "aileron": 1.0,
    "elevator": -1.0,
    "rudder": -1.0,
    "elevon_left": -1.0,
    "elevon_right": -1.0,
}
MOTORS = range(33, 41)


class ApMapError(ValueError):
    """An ArduPilot log lacking what the import needs."""


def _best(log: ApLog, name: str, summary: ImportSummary, ok: Any = None) -> str | None:
    keys_ = [k for k in log.tables if k == name or k.startswith(name + ":")]
    if not keys_:
        return None
    score = {
        k: int(np.sum(ok(log.tables[k]))) if ok else len(log.tables[k]["TimeUS"]) for k in keys_
    }
    best = max(keys_, key=lambda k: score[k])
    for k in keys_:
        if k != best:
            summary.skip(k, f"{score[k]} usable samples against {score[best]} in {best}")
    return best if score[best] else None


def _gps_ok(tab: Table) -> np.ndarray:
    return np.asarray(tab["Status"]) >= 3


def clock(log: ApLog, gps_key: str | None) -> ClockMap:
    """Boot us -> GPS ns: telemetry ``SYSTEM_TIME`` pairs, else DataFlash ``GPS`` week/ms."""
    if log.clock_pairs is not None:
        return ClockMap(log.clock_pairs[0], log.clock_pairs[1], "SYSTEM_TIME")
    if gps_key is None:
        raise ApMapError("no GPS with a 3D fix: cannot map to GPS time")
    g = log.tables[gps_key]
    ok = _gps_ok(g) & (np.asarray(g["GWk"]) > 0)
    week, week_ms = np.asarray(g["GWk"], np.int64)[ok], np.asarray(g["GMS"], np.int64)[ok]
    gps_ns = week_ms_to_gps_ns(week, week_ms)
    utc_us = gps_ns_to_unix_us(gps_ns)  # ClockMap takes UTC us
    return ClockMap(np.asarray(g["TimeUS"], np.int64)[ok], utc_us, gps_key)


def imu(tab: Table, c: ClockMap) -> Out:
    t = c.gps_ns_of(tab["TimeUS"])
    f = np.column_stack([tab[f"Acc{a}"] for a in "XYZ"]).astype(float).tolist()
    w = np.column_stack([tab[f"Gyr{a}"] for a in "XYZ"]).astype(float).tolist()
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 4_000_000)) * 1e-9
    for ti, fi, wi, d in zip(t.tolist(), f, w, dt.tolist(), strict=True):
        yield keys.IMU, m.ImuSample(ti, "ardupilot", tuple(fi), tuple(wi), d), ti  # type: ignore[arg-type]


def gnss(tab: Table, gpa: Table | None, c: ClockMap) -> Out:
    """GPS (3D fixes; Alt is AMSL: the geoid undulation is added, :mod:`shared.geoid`) + GPA
    accuracies -> GnssPos, GnssVel."""
    ok = _gps_ok(tab)
    t = c.gps_ns_of(tab["TimeUS"])
    spd, crs = np.asarray(tab["Spd"], float), np.radians(np.asarray(tab["GCrs"], float))
    vz = np.nan_to_num(np.asarray(tab["VZ"], float))
    n = len(t)
    acc = {k: np.full(n, d) for k, d in (("HAcc", 2.0), ("VAcc", 4.0), ("SAcc", 0.3))}
    src = gpa if gpa is not None and len(gpa.get("TimeUS", ())) == n else tab
    for k in acc:
        if k in src:
            acc[k] = np.where(np.asarray(src[k], float) > 0, np.asarray(src[k], float), acc[k])
    for i in np.nonzero(ok)[0].tolist():
        ti = int(t[i])
        lat, lon = float(np.radians(tab["Lat"][i])), float(np.radians(tab["Lng"][i]))
        lla = (lat, lon, amsl_to_ellipsoidal(float(tab["Alt"][i]), lat, lon))
        h, v, s = float(acc["HAcc"][i]), float(acc["VAcc"][i]), float(acc["SAcc"][i])
        vel = (float(spd[i] * np.cos(crs[i])), float(spd[i] * np.sin(crs[i])), float(vz[i]))
        yield keys.GNSS_POS, m.GnssPos(ti, "ardupilot", lla, (h, h, v)), ti
        yield keys.GNSS_VEL, m.GnssVel(ti, "ardupilot", vel, (s, s, s)), ti


def scalar(tab: Table, field: str, suffix: str, c: ClockMap, sigma: float) -> Out:
    make: Any = {keys.AIRSPEED: m.Airspeed, keys.BARO: m.Baro}[suffix]
    for ti, v in zip(
        c.gps_ns_of(tab["TimeUS"]).tolist(), np.asarray(tab[field], float).tolist(), strict=True
    ):
        if np.isfinite(v) and (suffix != keys.AIRSPEED or v >= 0):
            yield suffix, make(ti, "ardupilot", v, sigma), ti


def _norm(
    pwm: np.ndarray, p: dict[str, float], n: int, throttle: bool, reverse: bool = True
) -> np.ndarray:
    lo, hi = p.get(f"SERVO{n}_MIN", 1100.0), p.get(f"SERVO{n}_MAX", 1900.0)
    if throttle:
        return (pwm - lo) / (hi - lo)
    tr = p.get(f"SERVO{n}_TRIM", 1500.0)
    x = np.where(pwm >= tr, (pwm - tr) / max(hi - tr, 1.0), (pwm - tr) / max(tr - lo, 1.0))
    return -x if reverse and p.get(f"SERVO{n}_REVERSED", 0.0) else x


def servo_commands(
    log: ApLog, names: tuple[str, ...], overrides: tuple[MapSpec, ...], summary: ImportSummary
) -> tuple[np.ndarray, np.ndarray]:
    """(boot us (N,), u (N, len(names))) from RCOU and the SERVOn_* parameters."""
    if "RCOU" not in log.tables:
        raise ApMapError("no RCOU (servo output) messages")
    tab, p = log.tables["RCOU"], log.params
    funcs = {n: int(p.get(f"SERVO{n}_FUNCTION", 0)) for n in range(1, 17) if f"C{n}" in tab}
    motors = [n for n, f in funcs.items() if f in MOTORS]
    surfaces = [n for n, f in funcs.items() if f in FUNCTIONS and f != 70]
    quad = p.get("Q_ENABLE", 0.0) > 0
    kind = (
        "quadplane (VTOL)" if quad else "multicopter" if motors and not surfaces else "fixed-wing"
    )
    summary.vehicle = f"{kind} (SERVOn_FUNCTION{', Q_ENABLE=1' if quad else ''})"
    by = {s.name: s for s in overrides}
    if kind == "multicopter" and any(n not in by for n in names):
        raise ApMapError(
            f"this log is from a multicopter (SERVOn_FUNCTION motors {motors}, no surfaces): "
            "if it is a plane, name every command with --map NAME=[-]RCOU[n]"
        )
    for n in motors:
        summary.skip(f"RCOU.C{n}", f"SERVO{n}_FUNCTION={funcs[n]} (motor {funcs[n] - 32})")
    cols = []
    for name in names:
        if name in by:
            s = by[name]
            if s.topic != "RCOU" or f"C{s.index}" not in tab:
                raise ApMapError(f"--map {name}: RCOU[{s.index}] is not in the log")
            cols.append(
                s.gain
                * _norm(
                    np.asarray(tab[f"C{s.index}"], float), p, s.index, name == "throttle", False
                )
            )
            summary.mapping[name] = f"{s} (--map)"
            continue
        outs = [n for n, f in funcs.items() if FUNCTIONS.get(f) == name]
        if (
            not outs
            and name.startswith("elevon")
            and {"aileron", "elevator"} <= set(FUNCTIONS.get(f) for f in funcs.values())
        ):
            raise ApMapError(
                f"{name}: the log has aileron/elevator outputs, not elevons; use --platform tp2"
            )
        if not outs:
            raise ApMapError(
                f"no SERVOn_FUNCTION for {name} in the log; name it with --map {name}=RCOU[n]"
            )
        vals = [_norm(np.asarray(tab[f"C{n}"], float), p, n, name == "throttle") for n in outs]
        cols.append(SENSE[name] * np.mean(vals, axis=0))
        sign = "-" if SENSE[name] < 0 else ""
        summary.mapping[name] = sign + " avg ".join(f"RCOU.C{n}" for n in outs)
    u = np.column_stack(cols)
    u[:, 0] = np.clip(u[:, 0], 0.0, 1.0)
    u[:, 1:] = np.clip(u[:, 1:], -1.0, 1.0)
    ok = np.all(np.isfinite(u), axis=1)
    return np.asarray(tab["TimeUS"], np.int64)[ok], u[ok]


def ekf_track(log: ApLog, c: ClockMap, summary: ImportSummary) -> Out:
    """XKF1 (core 0) + ORGN (EKF origin) -> NavSolution on ``reference/autopilot``."""
    if "XKF1" not in log.tables:
        return
    if "ORGN" not in log.tables:
        summary.skip("XKF1", "no ORGN (EKF origin) message: NED positions cannot be placed")
        return
    o = log.tables["ORGN"]
    origin = np.array([np.radians(o["Lat"][0]), np.radians(o["Lng"][0]), float(o["Alt"][0])])
    x = log.tables["XKF1"]
    t = c.gps_ns_of(x["TimeUS"]).tolist()
    ned = np.column_stack([x["PN"], x["PE"], x["PD"]]).astype(float)
    vel = np.column_stack([x["VN"], x["VE"], x["VD"]]).astype(float).tolist()
    eul = np.radians(np.column_stack([x["Roll"], x["Pitch"], x["Yaw"]]).astype(float)).tolist()
    zero = (0.0, 0.0, 0.0)
    for i, ti in enumerate(t):
        la, lo, h = (float(v) for v in ned_to_lla(ned[i], origin))
        q0, q1, q2, q3 = (float(v) for v in quat_from_euler(*eul[i]))
        lla, q = (la, lo, h), (q0, q1, q2, q3)
        msg = m.NavSolution(
            ti, "ardupilot-ekf3", lla, tuple(vel[i]), q, zero, zero, zero, zero, 0, "ekf3"
        )  # type: ignore[arg-type]
        yield keys.REFERENCE_AUTOPILOT, msg, ti
