"""VDM estimator service (``vdmnav vdm`` / ``python -m services.vdm``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_parser, main_of

NAME = "vdm"


def build_parser(p: argparse.ArgumentParser) -> None:
    """VDM estimator arguments."""
    p.add_argument("--platform", help="platform config name or path (default tp2)")
    p.add_argument(
        "--reduce-after", dest="reduce_after", type=float, help="override reduce_after_s [s]"
    )
    p.add_argument(
        "--latency",
        choices=("predict", "rollback", "wait"),
        help="predict (default): each epoch at once from a predicted copy, the filter waits for "
        "GNSS as offline; rollback: GNSS waits 0, late GNSS back-propagated; wait: the filter's "
        "epochs only (up to the GNSS wait_s late)",
    )
    p.add_argument(
        "--gnss-wait",
        dest="gnss_wait_s",
        type=float,
        help="override the GNSS timers' waiting time [s] (default: the platform config's; "
        "0 with --latency rollback)",
    )
    p.add_argument(
        "--no-replay-topic",
        dest="replay_topic",
        action="store_const",
        const=False,
        help="do not publish back-propagated epochs on nav/vdm/replay",
    )


def add_parser(subparsers: Any) -> None:
    """``vdmnav vdm``."""
    add_service_parser(
        subparsers, NAME, "VDM estimator: resource manager, nav/vdm solution", build_parser, run
    )


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav vdm``."""
    return main_of(NAME, "services.vdm.service", args)
