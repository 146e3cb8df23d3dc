"""``vdmnav import csv DIR -o FLIGHT``: a folder of CSV tables -> a VDMNav flight log.

Layout (``docs/log-format.md``, section "Generic CSV import"): ``imu.csv``, ``gnss.csv``,
``commands.csv`` and optional ``airspeed.csv``, ``baro.csv``, ``rpm.csv``, ``reference.csv``;
all times ``t_s`` are GPS time in seconds (float: resolution ~0.25 us at today's GPS times).
The command columns are the commands of the ``--platform`` config (its kind's). A sigma column
left out is written as 0, "not given": the filters then use the config's sigma
(:mod:`vdm_estimator.sensor_sigma`); GNSS sigmas come as all three axes or none.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from shared import keys
from shared import messages as m
from shared.flightlog import FlightInfo, FlightLogWriter
from shared.progress import (
    ProgressFactory,
    ProgressFn,
    add_quiet_argument,
    command_progress,
    silent,
)
from vdm_estimator.importers.csv_tables import Col, DataImportError, read_table
from vdm_estimator.importers.output import PLATFORM_HELP, fail, part_file, platform_commands
from vdm_estimator.outages import parse_outage
from vdm_estimator.sensor_sigma import NO_SIGMA

#: Command names of each generated model, in ``u`` order (docs/conventions.md); a test checks
#: them against the generated ``U_NAMES``. The importers take them from the ``--platform`` config.
PLATFORM_ACTUATORS: dict[str, tuple[str, ...]] = {
    "tp2": ("throttle", "aileron", "elevator", "rudder"),
    "concordes": ("throttle", "elevon_left", "elevon_right"),
}
T = Col("t_s", 0.0, 1e10)
SIG = 1e-9  # smallest accepted standard deviation
IMU_COLS = (
    [T]
    + [Col(f"acc_{a}", -400.0, 400.0) for a in "xyz"]
    + [Col(f"gyro_{a}", -40.0, 40.0) for a in "xyz"]
)
LLA_COLS = [
    Col("lat_deg", -90.0, 90.0),
    Col("lon_deg", -180.0, 180.0),
    Col("height_m", -1000.0, 30000.0),
]
VEL_COLS = [Col(f"vel_{a}", -200.0, 200.0) for a in "ned"]
GNSS_STD = [Col(f"std_{a}", SIG, 1e4, False) for a in "ned"] + [
    Col(f"std_vel_{a}", SIG, 1e3, False) for a in "ned"
]
GNSS_COLS = [T, *LLA_COLS, *VEL_COLS, *GNSS_STD]
REF_COLS = [T, *LLA_COLS, *VEL_COLS] + [Col(f"q{a}", -1.0, 1.0) for a in "wxyz"]
OPTIONAL: dict[str, tuple[str, list[Col], str]] = {
    # file: (key suffix, columns, sigma column)
    "airspeed.csv": (
        keys.AIRSPEED,
        [T, Col("tas_mps", 0.0, 200.0), Col("sigma_mps", SIG, 100.0, False)],
        "sigma_mps",
    ),
    "baro.csv": (
        keys.BARO,
        [T, Col("height_m", -1000.0, 30000.0), Col("sigma_m", SIG, 1000.0, False)],
        "sigma_m",
    ),
    "rpm.csv": (
        keys.RPM,
        [T, Col("rpm", 0.0, 60000.0), Col("sigma_rpm", SIG, 1e4, False)],
        "sigma_rpm",
    ),
}


def _ns(t: np.ndarray) -> list[int]:
    return [int(x) for x in np.round(t * 1e9).astype(np.int64)]


def _rows(tab: dict[str, np.ndarray], names: list[str]) -> list[tuple[float, ...]]:
    return [tuple(r) for r in np.column_stack([tab[n] for n in names]).tolist()]


def _imu(
    w: FlightLogWriter, tab: dict[str, np.ndarray], progress: ProgressFn | None
) -> tuple[int, int]:
    t = tab["t_s"]
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.01))
    f = _rows(tab, ["acc_x", "acc_y", "acc_z"])
    g = _rows(tab, ["gyro_x", "gyro_y", "gyro_z"])
    tn = _ns(t)
    for i, ti in enumerate(tn):
        w.write(keys.IMU, m.ImuSample(ti, "csv", f[i], g[i], float(dt[i])))  # type: ignore[arg-type]
        if progress is not None:
            progress(ti)
    return tn[0], tn[-1]


def _sigmas(path: Path, tab: dict[str, np.ndarray], names: list[str]) -> None:
    """Fill absent sigma columns ``names`` with :data:`NO_SIGMA`: all three or none."""
    given = [k for k in names if k in tab]
    if given and len(given) != len(names):
        raise DataImportError(
            f"{path}: columns {','.join(names)}: give all three or none (got {','.join(given)})"
        )
    for k in names:
        tab.setdefault(k, np.full(len(tab["t_s"]), NO_SIGMA))


def _gnss(w: FlightLogWriter, tab: dict[str, np.ndarray], path: Path) -> None:
    _sigmas(path, tab, ["std_n", "std_e", "std_d"])
    _sigmas(path, tab, ["std_vel_n", "std_vel_e", "std_vel_d"])
    lla = np.column_stack(
        [np.radians(tab["lat_deg"]), np.radians(tab["lon_deg"]), tab["height_m"]]
    ).tolist()
    vel = _rows(tab, ["vel_n", "vel_e", "vel_d"])
    sp = _rows(tab, ["std_n", "std_e", "std_d"])
    sv = _rows(tab, ["std_vel_n", "std_vel_e", "std_vel_d"])
    for i, ti in enumerate(_ns(tab["t_s"])):
        w.write(keys.GNSS_POS, m.GnssPos(ti, "csv", tuple(lla[i]), sp[i]))  # type: ignore[arg-type]
        w.write(keys.GNSS_VEL, m.GnssVel(ti, "csv", vel[i], sv[i]))  # type: ignore[arg-type]


def _commands(w: FlightLogWriter, path: Path, names: tuple[str, ...]) -> None:
    cols = [T] + [Col(n, 0.0 if n == "throttle" else -1.0, 1.0) for n in names]
    tab = read_table(path, cols)
    u = _rows(tab, list(names))
    for i, ti in enumerate(_ns(tab["t_s"])):
        w.write(keys.CC, m.ControlCommand(ti, "csv", u[i]))


def _reference(w: FlightLogWriter, path: Path) -> None:
    tab = read_table(path, REF_COLS)
    q = np.column_stack([tab[f"q{a}"] for a in "wxyz"])
    norm = np.linalg.norm(q, axis=1)
    bad = np.nonzero(np.abs(norm - 1.0) > 1e-3)[0]
    if bad.size:
        raise DataImportError(
            f"{path}: columns qw,qx,qy,qz, row {int(bad[0]) + 1}: quaternion "
            f"norm {norm[bad[0]]:.6f} is not 1"
        )
    q = (q / norm[:, None]).tolist()
    lla = np.column_stack(
        [np.radians(tab["lat_deg"]), np.radians(tab["lon_deg"]), tab["height_m"]]
    ).tolist()
    vel = _rows(tab, ["vel_n", "vel_e", "vel_d"])
    zero = (0.0, 0.0, 0.0)
    for i, ti in enumerate(_ns(tab["t_s"])):
        msg = m.Reference(ti, "csv", tuple(lla[i]), vel[i], tuple(q[i]), zero, zero, ())  # type: ignore[arg-type]
        w.write(keys.REFERENCE_TRUTH, msg)


def _optional(w: FlightLogWriter, path: Path, spec: tuple[str, list[Col], str]) -> None:
    suffix, cols, sig = spec
    tab = read_table(path, cols)
    val = tab[cols[1].name].tolist()
    sigma = tab.get(sig, np.full(len(val), NO_SIGMA)).tolist()
    make: Any = {keys.AIRSPEED: m.Airspeed, keys.BARO: m.Baro, keys.RPM: m.Rpm}[suffix]
    for i, ti in enumerate(_ns(tab["t_s"])):
        w.write(suffix, make(ti, "csv", val[i], sigma[i]))


def import_csv(
    folder: str | Path,
    out: str | Path,
    platform: str = "tp2",
    outages: tuple[tuple[float, float], ...] = (),
    progress: ProgressFactory | None = None,
) -> FlightInfo:
    """Convert a CSV folder to a flight log at ``out``; returns the flight info written.
    ``progress`` makes the progress report (over the IMU samples, the bulk of the log).

    Raises :class:`DataImportError` (file, column, row) on bad input."""
    d = Path(folder)
    names = platform_commands(platform)
    if not d.is_dir():
        raise DataImportError(f"{d}: not a folder")
    for req in ("imu.csv", "gnss.csv", "commands.csv"):
        if not (d / req).is_file():
            raise DataImportError(f"{d}: required file {req} is missing")
    imu = read_table(d / "imu.csv", IMU_COLS)
    gnss = read_table(d / "gnss.csv", GNSS_COLS)
    t0, t1 = int(round(imu["t_s"][0] * 1e9)), int(round(imu["t_s"][-1] * 1e9))
    info = FlightInfo(
        "imported-csv", platform, t0, (t1 - t0) * 1e-9, outages, extra={"source": str(d.resolve())}
    )
    with (progress or silent)(f"import {Path(out).name}", info.duration_s) as bar, \
            part_file(out) as tmp, FlightLogWriter(tmp, info) as w:  # fmt: skip
        _imu(w, imu, bar.callback(t0))
        _gnss(w, gnss, d / "gnss.csv")
        _commands(w, d / "commands.csv", names)
        for name, spec in OPTIONAL.items():
            if (d / name).is_file():
                _optional(w, d / name, spec)
        if (d / "reference.csv").is_file():
            _reference(w, d / "reference.csv")
    return info


def add_parser(subparsers: Any) -> None:
    """Register ``csv`` under ``vdmnav import``."""
    p = subparsers.add_parser("csv", help="import a folder of CSV tables (docs/log-format.md)")
    p.add_argument("dir", help="folder with imu.csv, gnss.csv, commands.csv, ...")
    p.add_argument("-o", "--output", required=True, help="flight log to write (.mcap)")
    p.add_argument("--platform", default="tp2", help=PLATFORM_HELP)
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
    """Run the CSV import; prints the error and returns 1 on bad input."""
    try:
        info = import_csv(args.dir, args.output, args.platform, tuple(args.outage),
                          command_progress(args.quiet))  # fmt: skip
    except DataImportError as exc:
        return fail(exc)
    print(f"wrote {args.output}: {info.duration_s:.1f} s of flight ({info.platform})")
    return 0
