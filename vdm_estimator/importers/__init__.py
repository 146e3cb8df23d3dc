"""Importers of real flight data into VDMNav flight logs: ``vdmnav import csv|ulog|ardupilot``."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(subparsers: Any) -> None:
    """Register ``vdmnav import`` with its ``csv``, ``ulog`` and ``ardupilot`` subcommands."""
    from vdm_estimator.importers import ardupilot, csv, ulog

    p = subparsers.add_parser("import", help="convert real flight data into a flight log")
    sub = p.add_subparsers(dest="import_format", metavar="FORMAT")
    csv.add_parser(sub)
    ulog.add_parser(sub)
    ardupilot.add_parser(sub)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Only reached without a format: print usage."""
    print("usage: vdmnav import {csv,ulog,ardupilot} ...")
    return 2
