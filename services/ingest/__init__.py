"""Sensor ingest service (``vdmnav ingest`` / ``python -m services.ingest``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_parser, main_of

NAME = "ingest"


def build_parser(p: argparse.ArgumentParser) -> None:
    """Ingest-specific arguments."""
    src = p.add_mutually_exclusive_group()
    src.add_argument("--replay", metavar="FLIGHT", help="MCAP flight log to replay")
    src.add_argument(
        "--mavlink", metavar="URL", help="PX4 over MAVLink, e.g. udpin:127.0.0.1:14550"
    )
    src.add_argument(
        "--sim", metavar="SCENARIO", help="live simulator flying SCENARIO (e.g. rtf14)"
    )
    p.add_argument("--seed", type=int, help="--sim: random seed (default 0)")
    p.add_argument(
        "--duration", type=float, metavar="S", help="--sim: flight duration (default: scenario's)"
    )
    p.add_argument(
        "--sim-chunk", dest="sim_chunk", type=float, metavar="S",
        help="--sim: flight seconds flown per chunk (default 0.5)",
    )  # fmt: skip
    p.add_argument(
        "--speed",
        type=float,
        help="replay/sim speed factor (1 = real time, 0 = as fast as possible)",
    )
    p.add_argument("--cc", choices=("log", "off"), help="replay the log's autopilot/cc (log)")
    p.add_argument(
        "--wait-subscribers", type=float, metavar="S", help="wait up to S s for an IMU subscriber"
    )
    p.add_argument("--clock", choices=("system_time", "timesync"), help="MAVLink clock-pair source")
    p.add_argument(
        "--servo-map", dest="servo_map", help="MAVLink outputs, e.g. 3:throttle,1:surface,2:surface"
    )
    p.add_argument("--mav-sysid", dest="mav_sysid", type=int, help="our MAVLink system id")
    p.add_argument(
        "--gps-input", dest="gps_input", choices=("coasting", "always"),
        help="--mavlink: send the VDM solution to the autopilot as GPS_INPUT while the VDM is "
        "coasting, or always (default: never)",
    )  # fmt: skip
    p.add_argument(
        "--gps-input-rate", dest="gps_input_rate", type=float, metavar="HZ",
        help="--gps-input: at most HZ messages a second (default 5)",
    )  # fmt: skip
    p.add_argument("--linger", type=float, metavar="S", help="keep running S s after a replay/sim")


def add_parser(subparsers: Any) -> None:
    """``vdmnav ingest``."""
    add_service_parser(
        subparsers,
        NAME,
        "sensor ingest: flight replay, live simulator or PX4 over MAVLink",
        build_parser,
        run,
    )


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav ingest``."""
    return main_of(NAME, "services.ingest.service", args)
