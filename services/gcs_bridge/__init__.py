"""GCS bridge (``vdmnav gcs_bridge`` / ``python -m services.gcs_bridge``)."""

from __future__ import annotations

import argparse
from typing import Any

from services.gcs_bridge.serve_address import serve_address_arg
from shared.service import add_service_parser, main_of

NAME = "gcs_bridge"


def build_parser(p: argparse.ArgumentParser) -> None:
    """GCS-bridge arguments."""
    p.add_argument("--rrd", help="save the rerun recording to this .rrd file")
    p.add_argument(
        "--serve",
        metavar="[HOST:]PORT",
        type=serve_address_arg,
        help="serve the live rerun view (gRPC) on this address, default host 127.0.0.1 "
        "(viewer: rerun --connect rerun+http://HOST:PORT/proxy)",
    )
    p.add_argument(
        "--serve-port", dest="serve_port", type=int, help="same as --serve 127.0.0.1:PORT"
    )
    p.add_argument("--web", action="store_true", default=None, help="also serve the web viewer")
    p.add_argument("--frame", choices=("ned", "enu"), help="local frame (default ned)")
    p.add_argument(
        "--log-rate",
        dest="log_rate_hz",
        type=float,
        help="log each source to rerun at most this often per flight second (default 10; 0: all)",
    )
    p.add_argument(
        "--qgc", metavar="URL", help="MAVLink to QGroundControl, e.g. udpout:127.0.0.1:14550"
    )
    p.add_argument("--qgc-sysid", dest="qgc_sysid", type=int, help="system id of the VDM vehicle")
    p.add_argument(
        "--qgc-signing-key",
        dest="qgc_signing_key",
        metavar="FILE",
        help="MAVLink 2 signing key file (64 hex digits or a passphrase): sign, refuse unsigned",
    )


def add_parser(subparsers: Any) -> None:
    """``vdmnav gcs_bridge``."""
    add_service_parser(
        subparsers, NAME, "ground side: rerun (and QGroundControl) bridge", build_parser, run
    )


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav gcs_bridge``."""
    return main_of(NAME, "services.gcs_bridge.service", args)
