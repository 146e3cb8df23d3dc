"""GiiNav service (``vdmnav giinav`` / ``python -m services.giinav``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_parser, main_of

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
    add_service_parser(
        subparsers, NAME, "conventional INS/GNSS navigator; VDM initial state", build_parser, run
    )


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav giinav``."""
    return main_of(NAME, "services.giinav.service", args)
