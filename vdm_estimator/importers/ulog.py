"""``vdmnav import ulog FILE -o FLIGHT``: a PX4 ULog -> a VDMNav flight log (via pyulog).

Which topic and instance feeds each stream: :mod:`vdm_estimator.importers.ulog_select`;
actuator mapping from the vehicle type and parameters: :mod:`.ulog_actuators`; unit and time
mapping: :mod:`.ulog_map`. The import prints a summary (:class:`.summary.ImportSummary`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shared.flightlog import FlightInfo
from shared.progress import ProgressFactory, add_quiet_argument, command_progress
from vdm_estimator.importers.csv_tables import DataImportError
from vdm_estimator.importers.output import PLATFORM_HELP, fail, platform_commands, write_imported
from vdm_estimator.importers.summary import ImportSummary
from vdm_estimator.importers.ulog_actuators import MapSpec, parse_map
from vdm_estimator.importers.ulog_map import UlogMapError, convert
from vdm_estimator.importers.ulog_select import AIRSPEED_NAMES, BARO_NAMES, GPS_NAMES, Topics
from vdm_estimator.outages import parse_outage

TOPICS = (
    "sensor_combined",
    *GPS_NAMES,
    *AIRSPEED_NAMES,
    *BARO_NAMES,
    "vehicle_status",
    "actuator_outputs",
    "actuator_servos",
    "actuator_motors",
    "actuator_controls_0",
    "actuator_controls_1",
)


@dataclass
class UlogData:
    """What the import reads from a ULog: topic tables (``name`` / ``name:k``) and parameters."""

    topics: Topics
    params: dict[str, float] = field(default_factory=dict)


def load_ulog(path: Path) -> UlogData:
    """Every instance of the topics VDMNav uses, and the initial parameters."""
    from pyulog import ULog  # type: ignore[import-untyped]

    try:
        ulog = ULog(str(path), list(TOPICS))
    except Exception as exc:  # pyulog raises assorted errors on bad files
        raise DataImportError(f"{path}: not a readable ULog file: {exc}") from exc
    out: Topics = {}
    for d in ulog.data_list:
        key = d.name if d.multi_id == 0 else f"{d.name}:{d.multi_id}"
        out[key] = {k: np.asarray(v) for k, v in d.data.items()}
    params = {str(k): float(v) for k, v in ulog.initial_parameters.items()}
    return UlogData(out, params)


def import_ulog(
    path: str | Path,
    out: str | Path,
    platform: str = "tp2",
    overrides: tuple[MapSpec, ...] = (),
    outages: tuple[tuple[float, float], ...] = (),
    progress: ProgressFactory | None = None,
) -> tuple[FlightInfo, ImportSummary]:
    """Convert a ULog to a flight log at ``out``; raises :class:`DataImportError` on bad input."""
    p = Path(path)
    commands = platform_commands(platform)
    data = load_ulog(p)
    summary = ImportSummary()
    try:
        items = list(convert(data.topics, data.params, commands, overrides, summary))
    except UlogMapError as exc:
        raise DataImportError(f"{p}: {exc}") from exc
    if not any(s == "sensor/imu" for s, _, _ in items):
        raise DataImportError(f"{p}: sensor_combined has no samples")
    info = write_imported(out, "imported-ulog", platform, items, outages, p,
                          progress)  # fmt: skip
    return info, summary


def map_arg(text: str) -> MapSpec:
    """argparse ``type=`` for ``--map NAME=[-]TOPIC[INDEX]``."""
    try:
        return parse_map(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def add_parser(subparsers: Any) -> None:
    """Register ``ulog`` under ``vdmnav import``."""
    p = subparsers.add_parser("ulog", help="import a PX4 ULog (.ulg)")
    p.add_argument("file", help="PX4 ULog file")
    p.add_argument("-o", "--output", required=True, help="flight log to write (.mcap)")
    p.add_argument("--platform", default="tp2", help=PLATFORM_HELP)
    p.add_argument(
        "--map",
        action="append",
        type=map_arg,
        default=[],
        metavar="NAME=[-]TOPIC[I]",
        help="take command NAME (throttle, aileron, elevator, rudder, elevon_left, elevon_right) "
        "from TOPIC's control/output I, negated with '-' (repeatable; overrides the mapping "
        "read from the parameters)",
    )
    p.add_argument(
        "--outage",
        action="append",
        type=parse_outage,
        default=[],
        metavar="START:DUR",
        help="GNSS outage to store with the flight (repeatable)",
    )
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the ULog import; prints the error and returns 1 on bad input."""
    try:
        info, summary = import_ulog(
            args.file, args.output, args.platform, tuple(args.map), tuple(args.outage),
            command_progress(args.quiet),
        )  # fmt: skip
    except DataImportError as exc:
        return fail(exc)
    print(summary.format(info.t0_ns))
    print(f"wrote {args.output}: {info.duration_s:.1f} s of flight ({info.platform})")
    return 0
