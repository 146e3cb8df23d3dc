"""Onboard Zenoh router as a process (``vdmnav router`` / ``python -m services.router``).

Opens a session in router mode and waits for SIGTERM/SIGINT. It has no service base: a router
only routes. Settings:

- ``--zenoh-config FILE.json5`` (the systemd unit's form): the file is used as written; only
  flags given on the command line (``--mode``, ``--listen``, ``--connect``, ``--cfg``...)
  override it;
- otherwise: router mode, listening on ``tcp/127.0.0.1:7447``, connecting nowhere, and a
  received message larger than ``MAX_MESSAGE_BYTES`` is refused by the router
  (``transport/link/rx/max_message_size``; the deployed json5 sets the same).
"""

from __future__ import annotations

import argparse
import logging
import threading
from dataclasses import replace
from typing import Any

from shared.errors import run_guarded
from shared.service import install_signal_handlers
from shared.zenoh_session import ZenohSettings, add_zenoh_args, open_session, settings_from_args

NAME = "router"
DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
#: largest message the router accepts [bytes]: twice the services' MAX_PAYLOAD_BYTES
MAX_MESSAGE_BYTES = 131_072
log = logging.getLogger(__name__)


def build_parser(p: argparse.ArgumentParser) -> None:
    """Router arguments (the shared Zenoh ones)."""
    add_zenoh_args(p)


def add_parser(subparsers: Any) -> None:
    """``vdmnav router``."""
    p = subparsers.add_parser(NAME, help="onboard Zenoh router")
    build_parser(p)
    p.set_defaults(func=run)


def router_settings(args: argparse.Namespace) -> ZenohSettings:
    """The router's Zenoh settings (see the module docstring)."""
    settings = settings_from_args(args)
    if settings.file:
        return settings  # as written, plus what the command line gave explicitly
    if not getattr(args, "mode", None):
        settings = replace(settings, mode="router")
    if not getattr(args, "listen", None) and settings.listen == ("tcp/127.0.0.1:0",):
        settings = replace(settings, listen=(DEFAULT_LISTEN,))
    if not getattr(args, "connect", None) and settings.connect == ("tcp/127.0.0.1:7447",):
        settings = replace(settings, connect=())
    cap = ("transport/link/rx/max_message_size", str(MAX_MESSAGE_BYTES))
    return replace(settings, extra=(cap, *settings.extra))


def run(args: argparse.Namespace) -> int:
    """Route until SIGTERM/SIGINT (exit 1 with one line for bad settings)."""
    return run_guarded(NAME, lambda: _route(args))


def _route(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s router %(levelname)s %(message)s")
    settings = router_settings(args)
    stop = threading.Event()
    install_signal_handlers(stop)
    conf = settings.to_config()
    with open_session(settings):
        log.info(
            "zenoh %s listening on %s", conf.get_json("mode"), conf.get_json("listen/endpoints")
        )
        while not stop.wait(0.2):
            pass
    return 0


def main() -> int:
    """``python -m services.router``."""
    p = argparse.ArgumentParser(prog="python -m services.router")
    build_parser(p)
    return run(p.parse_args())
