"""The ``vdmnav`` command. Each subcommand lives in its own module that provides
``add_parser(subparsers)`` (registering its parser with ``func=run``) and ``run(args) -> int``."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from shared.errors import run_guarded

#: Modules that register subcommands, in help order.
SUBCOMMAND_MODULES: tuple[str, ...] = (
    "vdm_estimator.demo",
    "vdm_estimator.config_cli",
    "vdm_estimator.codegen",
    "vdm_estimator.sim.cli",
    "vdm_estimator.importers",
    "vdm_estimator.navigate",
    "vdm_estimator.flight_export",
    "vdm_estimator.evaluation.cli",
    "vdm_estimator.bench",
    "vdm_estimator.report_cmd",
    "vdm_estimator.identify.cli",
    "vdm_estimator.identify.outage_check",
    "services.router",
    "services.ingest",
    "services.time_sync",
    "services.gcs_bridge",
    "services.recorder",
    "services.outage",
    "services.giinav",
    "services.vdm",
    "services.up",
    "shared.certs",
    "shared.flightlog_repair",
    "vdm_estimator.giinav.bench",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vdmnav",
        description="VDMNav: aerodynamically constrained navigation for fixed-wing drones",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    if not hasattr(args, "func"):
        parser.print_help()
        return 2
    return run_guarded(f"vdmnav {args.command}", lambda: int(args.func(args)))


if __name__ == "__main__":
    sys.exit(main())
