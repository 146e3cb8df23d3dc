"""Time-sync service (``vdmnav time_sync`` / ``python -m services.time_sync``)."""

from __future__ import annotations

import argparse
from typing import Any

from shared.service import add_service_parser, main_of

NAME = "time_sync"


def build_parser(p: argparse.ArgumentParser) -> None:
    """Time-sync arguments."""
    p.add_argument("--sigma-s", dest="sigma_s", type=float, help="clock-pair jitter 1-sigma [s]")
    p.add_argument("--forget", type=float, help="RLS forgetting factor (default 0.9995)")
    p.add_argument("--gate-sigma", dest="gate_sigma", type=float, help="outlier gate [sigma]")


def add_parser(subparsers: Any) -> None:
    """``vdmnav time_sync``."""
    add_service_parser(
        subparsers, NAME, "autopilot->GPS time model; re-tags control commands", build_parser, run
    )


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav time_sync``."""
    return main_of(NAME, "services.time_sync.service", args)
