"""GiiNav service (``vdmnav giinav`` / ``python -m services.giinav``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_args, main

NAME = "giinav"


def build_parser(p: argparse.ArgumentParser) -> None:
    """GiiNav arguments."""
    p.add_argument("--platform", help="platform config for the GNSS lever arm (default tp2)")
    p.add_argument("--imu", choices=("stim318", "mems"), help="IMU noise class (default stim318)")
    p.add_argument(
        "--publish-every",
        dest="publish_every",
        type=int,
        help="publish the solution after every n-th IMU sample (default 2: 50 Hz at 100 Hz)",
    )


def add_parser(subparsers: Any) -> None:
    """``vdmnav giinav``."""
    p = subparsers.add_parser(NAME, help="conventional INS/GNSS navigator; VDM initial state")
    add_service_args(p)
    build_parser(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav giinav``."""
    from services.giinav.service import run as run_service

    return main(NAME, args, run_service)
