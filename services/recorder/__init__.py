"""Recorder (``vdmnav record -o FLIGHT`` / ``python -m services.recorder -o FLIGHT``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_args, main

NAME = "recorder"


def build_parser(p: argparse.ArgumentParser) -> None:
    """Recorder arguments."""
    p.add_argument("-o", "--output", help="flight log to write (.mcap)")
    p.add_argument("--scenario", help="scenario name stored in the flight info")
    p.add_argument("--platform", help="platform name stored in the flight info")
    p.add_argument(
        "--log-time", dest="log_time", choices=("arrival", "stamp"), help="MCAP log time source"
    )


def add_parser(subparsers: Any) -> None:
    """``vdmnav record``."""
    p = subparsers.add_parser("record", help="record all Zenoh traffic into a flight log")
    add_service_args(p)
    build_parser(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav record``."""
    from services.recorder.service import run as run_service

    return main(NAME, args, run_service)
