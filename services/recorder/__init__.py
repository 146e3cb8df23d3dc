"""Recorder (``vdmnav record -o FLIGHT`` / ``python -m services.recorder -o FLIGHT``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_parser, main_of

NAME = "recorder"


def build_parser(p: argparse.ArgumentParser) -> None:
    """Recorder arguments."""
    p.add_argument("-o", "--output", help="flight log to write (.mcap)")
    p.add_argument("--scenario", help="scenario name stored in the flight info")
    p.add_argument("--platform", help="platform name stored in the flight info")
    p.add_argument("--flush-s", dest="flush_s", type=float,
                   help="flush the open chunk every S s (default 0.5; at most 1)")  # fmt: skip
    p.add_argument("--rotate-min", dest="rotate_min", type=float,
                   help="start a new file (NAME.1.mcap, ...) every N minutes (default 60, "
                   "bounding the summary's chunk index at ~3 MB; 0: never)")  # fmt: skip
    p.add_argument(
        "--log-time", dest="log_time", choices=("arrival", "stamp"), help="MCAP log time source"
    )


def add_parser(subparsers: Any) -> None:
    """``vdmnav record``."""
    add_service_parser(
        subparsers, "record", "record all Zenoh traffic into a flight log", build_parser, run
    )


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav record``."""
    return main_of(NAME, "services.recorder.service", args)
