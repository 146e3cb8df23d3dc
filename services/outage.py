"""``vdmnav outage start --duration 300`` / ``vdmnav outage stop``: one Zenoh put, answered.

Payload (see ``docs/services.md``): a msgpack :class:`~shared.messages.GnssOutageCommand` on
``vdmnav/<vehicle>/cmd/gnss_outage``; ingest answers it with a
:class:`~shared.messages.CommandAck` on ``ack/ingest`` (:mod:`shared.commands`), which this
command waits for (``--ack-timeout``) and prints. Exit 0: accepted; 1: rejected; 2: no answer.
Onboard the router lets only the ground identity command: ``--tls DIR`` (identity ``ground``
unless ``--identity``)."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import zenoh

from shared import keys
from shared.commands import ack_key
from shared.messages import CommandAck, GnssOutageCommand, decode, encode
from shared.service import gps_now_ns
from shared.zenoh_session import add_zenoh_args, open_session, settings_from_args


def outage_command(
    active: bool, duration_s: float = 0.0, source: str = "cli", start_t_ns: int = 0
) -> GnssOutageCommand:
    """The command message (``duration_s`` 0 = until stopped; ``start_t_ns`` flight time it
    starts at, 0 = on arrival)."""
    if duration_s < 0:
        raise ValueError(f"outage duration must be >= 0 s, got {duration_s}")
    if start_t_ns < 0:
        raise ValueError(f"outage start time must be >= 0 ns, got {start_t_ns}")
    return GnssOutageCommand(t_ns=gps_now_ns(), source=source, active=active,
                             duration_s=float(duration_s), start_t_ns=int(start_t_ns))  # fmt: skip


def send(
    session: zenoh.Session, cmd: GnssOutageCommand, vehicle: str = keys.DEFAULT_VEHICLE
) -> None:
    """Put one outage command, blocking under congestion."""
    session.put(
        keys.key(keys.CMD_GNSS_OUTAGE, vehicle),
        encode(cmd),
        congestion_control=zenoh.CongestionControl.BLOCK,
    )


def build_parser(p: argparse.ArgumentParser) -> None:
    """Arguments of ``vdmnav outage``."""
    add_zenoh_args(p)
    p.add_argument("--vehicle", default=keys.DEFAULT_VEHICLE, help="vehicle id")
    p.add_argument(
        "--settle", type=float, default=1.0, help="seconds to wait for routes before the put"
    )
    p.add_argument("action", choices=("start", "stop"))
    p.add_argument("--duration", type=float, default=0.0, help="seconds of outage (0 = until stop)")
    p.add_argument("--at-ns", type=int, default=0,
                   help="flight (GPS) time [ns] the outage starts at (0 = on arrival)")  # fmt: skip
    p.add_argument("--ack-timeout", type=float, default=5.0, help="seconds to wait for the answer")
    p.set_defaults(identity="ground")


def add_parser(subparsers: Any) -> None:
    """``vdmnav outage``."""
    p = subparsers.add_parser("outage", help="start or stop a GNSS outage (one Zenoh put)")
    build_parser(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Open a session, put the command, wait for ingest's answer, close."""
    start = args.action == "start"
    cmd = outage_command(
        start, args.duration if start else 0.0, start_t_ns=args.at_ns if start else 0
    )
    acks: list[CommandAck] = []

    def on_ack(sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes())
        if isinstance(msg, CommandAck) and msg.command_t_ns == cmd.t_ns:
            acks.append(msg)

    with open_session(settings_from_args(args)) as session:
        _sub = session.declare_subscriber(keys.key(ack_key("ingest"), args.vehicle), on_ack)
        time.sleep(max(args.settle, 0.0))  # let subscriptions propagate before the put
        send(session, cmd, args.vehicle)
        print(f"sent {cmd}")
        end = time.monotonic() + max(args.ack_timeout, 0.0)
        while not acks and time.monotonic() < end:
            time.sleep(0.05)
    if not acks:
        print(f"no answer from ingest within {args.ack_timeout:g} s")
        return 2
    ack = acks[0]
    print("accepted by ingest" if ack.accepted else f"rejected by ingest: {ack.reason}")
    return 0 if ack.accepted else 1


def main() -> int:
    """``python -m services.outage``."""
    p = argparse.ArgumentParser(prog="python -m services.outage")
    build_parser(p)
    return run(p.parse_args())


if __name__ == "__main__":
    sys.exit(main())
