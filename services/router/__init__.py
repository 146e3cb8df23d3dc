"""Onboard Zenoh router as a process (``vdmnav router`` / ``python -m services.router``).

Opens a session in router mode and waits for SIGTERM/SIGINT. It has no service base: a router
only routes. Settings:

- ``--zenoh-config FILE.json5`` (the systemd unit's form): the file is used as written; only
  flags given on the command line (``--mode``, ``--listen``, ``--connect``, ``--cfg``...)
  override it;
- otherwise: router mode, listening on ``tcp/127.0.0.1:7447``, connecting nowhere, and a
  received message larger than ``MAX_MESSAGE_BYTES`` is refused by the router
  (``transport/link/rx/max_message_size``; the deployed json5 sets the same).

When its configuration enables access control (the deployed
``deploy/zenoh/onboard-router.json5``), it counts what the access control refuses
(:mod:`services.router.acl_count`) and puts a :class:`~shared.messages.Status` on
``vdmnav/<vehicle>/status/router`` once a second and on query (counters ``denied``,
``denied_<kind>``, ``unknown_identity``).
"""

from __future__ import annotations

import argparse
import json
import logging
import threading
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from services.router.acl_count import AclCounter
from shared import keys
from shared.errors import run_guarded
from shared.messages import Status, encode
from shared.service import gps_now_ns, install_signal_handlers
from shared.zenoh_session import ZenohSettings, add_zenoh_args, open_session, settings_from_args

NAME = "router"
DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
#: largest message the router accepts [bytes]: twice the services' MAX_PAYLOAD_BYTES
MAX_MESSAGE_BYTES = 131_072
log = logging.getLogger(__name__)


def build_parser(p: argparse.ArgumentParser) -> None:
    """Router arguments (the shared Zenoh ones)."""
    add_zenoh_args(p)
    p.add_argument("--vehicle", default=keys.DEFAULT_VEHICLE, help="vehicle id (status key)")
    p.add_argument(
        "--acl-count",
        choices=("all", "sessions"),
        default="sessions",
        help="with access control: count unknown sessions (sessions, the default) or also "
        "refused messages (all: the core logs a line per routed message; twice the router's "
        "CPU, and its routing threads wait on the log pipe)",
    )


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
    acl_on = conf.get_json("access_control/enabled") == "true"
    acl = AclCounter(getattr(args, "acl_count", "sessions")) if acl_on else None
    if acl is not None:
        acl.start()  # before the session: it owns the core's log from the start
    status_key = keys.status_key(NAME, getattr(args, "vehicle", keys.DEFAULT_VEHICLE))
    with open_session(settings) as session:
        if acl is not None:
            _q = session.declare_queryable(
                status_key, lambda q: q.reply(status_key, encode(acl_status(acl)))
            )
        log.info("zenoh %s listening on %s (access control %s)", conf.get_json("mode"),
                 conf.get_json("listen/endpoints"), "on" if acl else "off")  # fmt: skip
        while not stop.wait(1.0 if acl else 0.2):
            if acl is not None:
                session.put(status_key, encode(acl_status(acl)))
    return 0


def acl_status(acl: AclCounter) -> Status:
    """The router's status: the access-control counters."""
    counters = {"denied": 0, "unknown_identity": 0, **acl.snapshot()}
    return Status(t_ns=gps_now_ns(), source=NAME, counters=counters,
                  metrics={"log_lines": float(acl.lines)})  # fmt: skip


def main() -> int:
    """``python -m services.router``."""
    p = argparse.ArgumentParser(prog="python -m services.router")
    build_parser(p)
    return run(p.parse_args())


DEPLOYED_CONFIG = Path(__file__).resolve().parents[2] / "deploy" / "zenoh" / "onboard-router.json5"


def secure_args(cert_dir: str | Path, endpoints: Sequence[str]) -> list[str]:
    """Command-line arguments that run the deployed router configuration (TLS and access
    control as written) with its certificates in ``cert_dir`` and its listeners moved to
    ``endpoints`` (``tls/127.0.0.1:PORT`` ...): what ``vdmnav up`` and the tests start."""
    d = Path(cert_dir)
    tls = {
        "root_ca_certificate": str(d / "ca.pem"),
        "listen_certificate": str(d / "router.pem"),
        "listen_private_key": str(d / "router.key"),
    }
    out = ["--zenoh-config", str(DEPLOYED_CONFIG)]
    for ep in endpoints:
        out += ["--listen", ep]
    for k, v in tls.items():
        out += ["--cfg", f"transport/link/tls/{k}:{json.dumps(v)}"]
    return out
