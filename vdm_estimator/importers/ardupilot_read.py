"""Reading ArduPilot DataFlash (``.bin``) and telemetry (``.tlog``) logs into record tables.

Both are read with pymavlink's ``mavutil.mavlink_connection``. A table is ``{field: (N,) array}``
keyed by DataFlash message name and instance (``IMU``, ``IMU:1``, ...). Telemetry logs are
brought to the same names and units: ``SCALED_IMU`` -> ``IMU`` (mG, mrad/s -> m/s^2, rad/s),
``GPS_RAW_INT`` -> ``GPS``, ``SERVO_OUTPUT_RAW`` -> ``RCOU``, ``VFR_HUD`` -> ``ARSP``,
``SCALED_PRESSURE`` -> ``BARO`` (standard-atmosphere height), ``PARAM_VALUE`` -> parameters,
with ``SYSTEM_TIME`` pairs for the clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vdm_estimator.importers.csv_tables import DataImportError

Table = dict[str, np.ndarray]
DF_TYPES = ("IMU", "GPS", "GPA", "RCOU", "ARSP", "BARO", "XKF1", "ORGN", "PARM", "MSG")
TLOG_TYPES = (
    "SCALED_IMU", "RAW_IMU", "GPS_RAW_INT", "SERVO_OUTPUT_RAW", "VFR_HUD", "SCALED_PRESSURE",
    "PARAM_VALUE", "SYSTEM_TIME", "HEARTBEAT",
)  # fmt: skip
G0 = 9.80665


@dataclass
class ApLog:
    """Record tables (``NAME`` / ``NAME:i``, times ``TimeUS`` boot us), parameters, text
    messages, and for telemetry logs the ``SYSTEM_TIME`` pairs (boot us, Unix us)."""

    tables: dict[str, Table]
    params: dict[str, float] = field(default_factory=dict)
    texts: list[str] = field(default_factory=list)
    kind: str = "dataflash"
    clock_pairs: tuple[np.ndarray, np.ndarray] | None = None


def _collect(rows: dict[str, list[dict[str, Any]]]) -> dict[str, Table]:
    out: dict[str, Table] = {}
    for key, rs in rows.items():
        names = [k for k in rs[0] if not k.startswith("_")]
        out[key] = {n: np.asarray([r.get(n, np.nan) for r in rs]) for n in names}
    return out


def read_ardupilot(path: Path) -> ApLog:
    """Read a ``.bin`` DataFlash or ``.tlog`` telemetry log; :class:`DataImportError` if
    pymavlink cannot read it."""
    from pymavlink import mavutil  # type: ignore[import-untyped]

    tlog = path.suffix.lower() == ".tlog"
    if not path.is_file():
        raise DataImportError(f"{path}: no such file")
    try:
        conn = (
            mavutil.mavlink_connection(str(path), notimestamps=False)
            if tlog
            else (mavutil.mavlink_connection(str(path), dialect="ardupilotmega"))
        )
        types = list(TLOG_TYPES if tlog else DF_TYPES)
        rows: dict[str, list[dict[str, Any]]] = {}
        while True:
            m = conn.recv_match(type=types, blocking=False)
            if m is None:
                break
            d = m.to_dict()
            d["_t"] = getattr(m, "_timestamp", 0.0)
            name = m.get_type()
            inst = d.get("I", d.get("C", 0)) if not tlog else 0
            key = (
                name
                if not inst or name in ("RCOU", "PARM", "MSG", "ORGN")
                else f"{name}:{int(inst)}"
            )
            rows.setdefault(key, []).append(d)
    except DataImportError:
        raise
    except Exception as exc:  # pymavlink raises assorted errors on bad files
        raise DataImportError(f"{path}: not a readable ArduPilot log: {exc}") from exc
    return _from_tlog(rows) if tlog else _from_dataflash(rows)


def _from_dataflash(rows: dict[str, list[dict[str, Any]]]) -> ApLog:
    params = {str(r["Name"]): float(r["Value"]) for r in rows.pop("PARM", [])}
    texts = [str(r.get("Message", "")) for r in rows.pop("MSG", [])]
    return ApLog(_collect(rows), params, texts, "dataflash")


def _from_tlog(rows: dict[str, list[dict[str, Any]]]) -> ApLog:
    params = {str(r["param_id"]): float(r["param_value"]) for r in rows.get("PARAM_VALUE", [])}
    t: dict[str, list[dict[str, Any]]] = {}
    st = rows.get("SYSTEM_TIME", [])
    pairs = None
    ok = [r for r in st if r["time_unix_usec"] > 0]
    if ok:
        boot = np.array([r["time_boot_ms"] * 1000 for r in ok], np.int64)
        unix_us = np.array([r["time_unix_usec"] for r in ok], np.int64)
        pairs = (boot, unix_us)
    if pairs is None:
        raise DataImportError(
            "telemetry log without SYSTEM_TIME (unix time): cannot map to GPS time"
        )
    off_us = float(np.median(pairs[1] - pairs[0]))  # unix - boot

    def boot_us(r: dict[str, Any]) -> int:
        """Boot time of a message stamped only by the log's receive time."""
        return int(r["_t"] * 1e6 - off_us)

    imu = rows.get("SCALED_IMU") or rows.get("RAW_IMU") or []
    t["IMU"] = [
        {"TimeUS": r["time_boot_ms"] * 1000 if "time_boot_ms" in r else r.get("time_usec", 0),
         **{f"Acc{a}": r[f"{a.lower()}acc"] * 1e-3 * G0 for a in "XYZ"},
         **{f"Gyr{a}": r[f"{a.lower()}gyro"] * 1e-3 for a in "XYZ"}}
        for r in imu
    ]  # fmt: skip
    t["GPS"] = [
        {"TimeUS": boot_us(r), "Status": r["fix_type"], "Lat": r["lat"] * 1e-7,
         "Lng": r["lon"] * 1e-7, "Alt": r["alt"] * 1e-3, "Spd": r["vel"] * 1e-2,
         "GCrs": r["cog"] * 1e-2, "VZ": np.nan, "HAcc": r.get("h_acc", 0) * 1e-3,
         "VAcc": r.get("v_acc", 0) * 1e-3, "SAcc": r.get("vel_acc", 0) * 1e-3}
        for r in rows.get("GPS_RAW_INT", [])
    ]  # fmt: skip
    t["RCOU"] = [
        {"TimeUS": r["time_usec"], **{f"C{i}": r.get(f"servo{i}_raw", 0) for i in range(1, 17)}}
        for r in rows.get("SERVO_OUTPUT_RAW", [])
    ]
    t["ARSP"] = [{"TimeUS": boot_us(r), "Airspeed": r["airspeed"]} for r in rows.get("VFR_HUD", [])]
    t["BARO"] = [
        {
            "TimeUS": r["time_boot_ms"] * 1000,
            "Alt": 44330.0 * (1.0 - (r["press_abs"] / 1013.25) ** 0.1903),
        }
        for r in rows.get("SCALED_PRESSURE", [])
    ]
    texts = [f"heartbeat type {r['type']}" for r in rows.get("HEARTBEAT", [])[:1]]
    tables = {k: _collect({k: v})[k] for k, v in t.items() if v}
    return ApLog(tables, params, texts, "tlog", pairs)
