"""Onboard Zenoh router as a process (``vdmnav router`` / ``python -m services.router``).

Opens a session in router mode (listen and connect endpoints from the shared Zenoh arguments
or a json5 file given with ``--zenoh-config``) and waits for SIGTERM/SIGINT. It has no service
base: a router only routes."""

from __future__ import annotations

import argparse
import logging
import threading
from dataclasses import replace
from typing import Any

from shared.service import install_signal_handlers
from shared.zenoh_session import add_zenoh_args, open_session, settings_from_args

NAME = "router"
DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
log = logging.getLogger(__name__)


def build_parser(p: argparse.ArgumentParser) -> None:
    """Router arguments (the shared Zenoh ones)."""
    add_zenoh_args(p)


def add_parser(subparsers: Any) -> None:
    """``vdmnav router``."""
    p = subparsers.add_parser(NAME, help="onboard Zenoh router")
    build_parser(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Route until SIGTERM/SIGINT."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s router %(levelname)s %(message)s")
    settings = settings_from_args(args)
    if not getattr(args, "mode", None):
        settings = replace(settings, mode="router")
    if not getattr(args, "listen", None) and settings.listen == ("tcp/127.0.0.1:0",):
        settings = replace(settings, listen=(DEFAULT_LISTEN,))
    if not getattr(args, "connect", None) and settings.connect == ("tcp/127.0.0.1:7447",):
        settings = replace(settings, connect=())
    stop = threading.Event()
    install_signal_handlers(stop)
    with open_session(settings):
        log.info("zenoh %s listening on %s", settings.mode, ", ".join(settings.listen))
        while not stop.wait(0.2):
            pass
    return 0


def main() -> int:
    """``python -m services.router``."""
    p = argparse.ArgumentParser(prog="python -m services.router")
    build_parser(p)
    return run(p.parse_args())
