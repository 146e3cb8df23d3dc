"""``vdmnav import ulog FILE -o FLIGHT``: a PX4 ULog -> a VDMNav flight log (via pyulog).

Topic selection and unit / time mapping live in :mod:`vdm_estimator.importers.ulog_map`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from shared.flightlog import FlightInfo, FlightLogWriter
from vdm_estimator.importers.csv import PLATFORM_ACTUATORS
from vdm_estimator.importers.csv_tables import DataImportError
from vdm_estimator.importers.ulog_map import (
    AIRSPEED_NAMES,
    GPS_NAMES,
    Table,
    UlogMapError,
    convert,
)
from vdm_estimator.outages import parse_outage

TOPICS = (
    "sensor_combined",
    *GPS_NAMES,
    *AIRSPEED_NAMES,
    "vehicle_air_data",
    "actuator_outputs",
    "actuator_servos",
    "actuator_motors",
    "actuator_controls_0",
)


def load_topics(path: Path) -> dict[str, Table]:
    """The topics VDMNav uses (instance 0 of each) as ``{topic: {field: (N,) array}}``."""
    from pyulog import ULog  # type: ignore[import-untyped]

    try:
        ulog = ULog(str(path), list(TOPICS))
    except Exception as exc:  # pyulog raises assorted errors on bad files
        raise DataImportError(f"{path}: not a readable ULog file: {exc}") from exc
    out: dict[str, Table] = {}
    for d in ulog.data_list:
        if d.multi_id == 0:
            out[d.name] = {k: np.asarray(v) for k, v in d.data.items()}
    return out


def import_ulog(
    path: str | Path,
    out: str | Path,
    platform: str = "tp2",
    servo_map: tuple[int, ...] | None = None,
    outages: tuple[tuple[float, float], ...] = (),
) -> FlightInfo:
    """Convert a ULog to a flight log at ``out``; raises :class:`DataImportError` on bad input."""
    p = Path(path)
    if platform not in PLATFORM_ACTUATORS:
        raise DataImportError(f"unknown platform {platform!r}")
    n_act = len(PLATFORM_ACTUATORS[platform])
    smap = servo_map or tuple(range(n_act - 1))
    topics = load_topics(p)
    try:
        items = list(convert(topics, n_act, smap))
    except UlogMapError as exc:
        raise DataImportError(f"{p}: {exc}") from exc
    imu_t = [t for s, _, t in items if s == "sensor/imu"]
    if not imu_t:
        raise DataImportError(f"{p}: sensor_combined has no samples")
    info = FlightInfo(
        "imported-ulog",
        platform,
        min(imu_t),
        (max(imu_t) - min(imu_t)) * 1e-9,
        outages,
        extra={"source": str(p.resolve())},
    )
    tmp = Path(out).with_suffix(Path(out).suffix + ".part")
    with FlightLogWriter(tmp, info) as w:
        for suffix, msg, t in items:
            w.write(suffix, msg, log_time_ns=t)
    tmp.replace(out)
    return info


def _servo_map(text: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(x) for x in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--servo-map {text!r}: expected e.g. 0,1,2") from exc
    if any(v < 0 for v in vals):
        raise argparse.ArgumentTypeError("--servo-map: indices must be >= 0")
    return vals


def add_parser(subparsers: Any) -> None:
    """Register ``ulog`` under ``vdmnav import``."""
    p = subparsers.add_parser("ulog", help="import a PX4 ULog (.ulg)")
    p.add_argument("file", help="PX4 ULog file")
    p.add_argument("-o", "--output", required=True, help="flight log to write (.mcap)")
    p.add_argument("--platform", default="tp2", choices=sorted(PLATFORM_ACTUATORS))
    p.add_argument(
        "--servo-map",
        type=_servo_map,
        default=None,
        help="servo/control indices of the platform's surfaces in order "
        "(default 0,1,2 for tp2: aileron, elevator, rudder)",
    )
    p.add_argument(
        "--outage",
        action="append",
        type=parse_outage,
        default=[],
        metavar="START:DUR",
        help="GNSS outage to store with the flight (repeatable)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the ULog import; prints the error and returns 1 on bad input."""
    try:
        info = import_ulog(
            args.file, args.output, args.platform, args.servo_map, tuple(args.outage)
        )
    except DataImportError as exc:
        print(f"error: {exc}")
        return 1
    print(f"wrote {args.output}: {info.duration_s:.1f} s of flight ({info.platform})")
    return 0
