"""``vdmnav import ardupilot FILE -o FLIGHT``: an ArduPilot DataFlash ``.bin`` or telemetry
``.tlog`` -> a VDMNav flight log (read with pymavlink; ``docs/log-format.md``).

Streams: IMU, GPS (+ GPA accuracies), RCOU through the SERVOn_* parameters
(:mod:`.ardupilot_map`), ARSP, BARO, and EKF3's XKF1 as a comparison track on
``reference/autopilot`` (``--no-ekf`` leaves it out). Prints the same summary as the ULog import.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from shared import keys
from shared.flightlog import FlightInfo
from shared.progress import ProgressFactory, add_quiet_argument, command_progress
from vdm_estimator.importers import ardupilot_map as am
from vdm_estimator.importers.ardupilot_read import read_ardupilot
from vdm_estimator.importers.csv_tables import DataImportError
from vdm_estimator.importers.output import PLATFORM_HELP, fail, platform_commands, write_imported
from vdm_estimator.importers.summary import ImportSummary
from vdm_estimator.importers.ulog import map_arg
from vdm_estimator.importers.ulog_actuators import MapSpec
from vdm_estimator.importers.ulog_map import _recorded, commands
from vdm_estimator.outages import parse_outage
from vdm_estimator.sensor_sigma import NO_SIGMA


def _items(
    path: Path,
    names: tuple[str, ...],
    overrides: tuple[MapSpec, ...],
    ekf: bool,
    s: ImportSummary,
) -> list[Any]:
    log = read_ardupilot(path)
    gps = am._best(log, "GPS", s, am._gps_ok)
    c = am.clock(log, gps)
    items: list[Any] = []
    ik = am._best(log, "IMU", s)
    if ik is None:
        raise am.ApMapError("no IMU messages")
    items += _recorded(am.imu(log.tables[ik], c), ik, s)
    if gps is None:
        raise am.ApMapError("no GPS messages with a 3D fix")
    gpa = log.tables.get(gps.replace("GPS", "GPA"))
    items += _recorded(am.gnss(log.tables[gps], gpa, c), gps, s)
    ak = am._best(log, "ARSP", s)
    if ak is not None:
        items += _recorded(am.scalar(log.tables[ak], "Airspeed", keys.AIRSPEED, c, NO_SIGMA), ak, s)
    bk = am._best(log, "BARO", s)
    if bk is not None:
        items += _recorded(am.scalar(log.tables[bk], "Alt", keys.BARO, c, NO_SIGMA), bk, s)
    t, u = am.servo_commands(log, names, overrides, s)
    items += _recorded(commands(t, u, c), "RCOU", s)
    if ekf:
        items += _recorded(am.ekf_track(log, c, s), "XKF1", s)
    elif "XKF1" in log.tables:
        s.skip("XKF1", "--no-ekf")
    return items


def import_ardupilot(
    path: str | Path,
    out: str | Path,
    platform: str = "tp2",
    overrides: tuple[MapSpec, ...] = (),
    outages: tuple[tuple[float, float], ...] = (),
    ekf: bool = True,
    progress: ProgressFactory | None = None,
) -> tuple[FlightInfo, ImportSummary]:
    """Convert an ArduPilot log to a flight log at ``out``; raises :class:`DataImportError`."""
    p = Path(path)
    names = platform_commands(platform)
    summary = ImportSummary()
    try:
        items = _items(p, names, overrides, ekf, summary)
    except (am.ApMapError, ValueError) as exc:
        if isinstance(exc, DataImportError):
            raise
        raise DataImportError(f"{p}: {exc}") from exc
    info = write_imported(out, "imported-ardupilot", platform, items, outages, p,
                          progress)  # fmt: skip
    return info, summary


def add_parser(subparsers: Any) -> None:
    """Register ``ardupilot`` under ``vdmnav import``."""
    p = subparsers.add_parser("ardupilot", help="import an ArduPilot DataFlash .bin or .tlog")
    p.add_argument("file", help="ArduPilot log (.bin DataFlash or .tlog telemetry)")
    p.add_argument("-o", "--output", required=True, help="flight log to write (.mcap)")
    p.add_argument("--platform", default="tp2", help=PLATFORM_HELP)
    p.add_argument("--map", action="append", type=map_arg, default=[], metavar="NAME=[-]RCOU[n]",
                   help="take command NAME from servo output n (normalised with SERVOn_MIN/MAX/"
                   "TRIM, sign as given; repeatable)")  # fmt: skip
    p.add_argument("--no-ekf", action="store_true", help="leave out the XKF1 comparison track")
    p.add_argument("--outage", action="append", type=parse_outage, default=[],
                   metavar="START:DUR", help="GNSS outage to store (repeatable)")  # fmt: skip
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the ArduPilot import; prints the error and returns 1 on bad input."""
    try:
        info, summary = import_ardupilot(
            args.file, args.output, args.platform, tuple(args.map), tuple(args.outage),
            not args.no_ekf, command_progress(args.quiet),
        )  # fmt: skip
    except DataImportError as exc:
        return fail(exc)
    print(summary.format(info.t0_ns))
    print(f"wrote {args.output}: {info.duration_s:.1f} s of flight ({info.platform})")
    return 0
