"""Commands from the ground: typed, answered, counted (``docs/services.md``, Commands).

A command is a msgpack message on ``vdmnav/<vehicle>/cmd/<name>`` whose kind is fixed by the
key (:data:`COMMANDS`). The onboard router's access control lets only the ground station's
identity put there, and only on these keys (``deploy/zenoh/onboard-router.json5``). The service
that owns a command (ingest: ``cmd/gnss_outage``; VDM: ``cmd/reduce_state``) decodes it with
:func:`receive`, which

- rejects a payload that is too large, does not decode, or decodes to another kind than the
  key's: counted like any rejected sample (``oversize`` / ``malformed`` / ``wrong_kind`` and
  ``rejected``, :meth:`Service.reject`) and in ``cmd_rejected``;
- counts a command the service refuses (``obey`` gives the reason) in ``cmd_rejected``, with
  one log line naming the key, the source and the reason;
- answers every command, obeyed or not, with a :class:`~shared.messages.CommandAck` on
  ``ack/<service>`` (the recorder stores commands and answers like every other key, so the
  flight log holds each command with its source, and what became of it).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from shared import keys
from shared.messages import (
    CommandAck,
    GnssOutageCommand,
    Message,
    MessageError,
    ReduceStateCommand,
    decode,
)
from shared.service import (
    MALFORMED,
    MAX_PAYLOAD_BYTES,
    OVERSIZE,
    WRONG_KIND,
    Service,
    gps_now_ns,
)

log = logging.getLogger(__name__)

#: command key suffix -> its message type
COMMANDS: dict[str, type[Message]] = {
    keys.CMD_GNSS_OUTAGE: GnssOutageCommand,
    keys.CMD_REDUCE_STATE: ReduceStateCommand,
}


class CommandError(MessageError):
    """A payload on a command key that is not that command; ``reason`` is the rejection
    counter it goes to (``malformed``, ``wrong_kind``, ``oversize``)."""

    def __init__(self, reason: str, text: str) -> None:
        super().__init__(text)
        self.reason = reason


def parse(suffix: str, payload: bytes) -> Message:
    """The command on ``suffix``; :class:`CommandError` naming the key if it is not one."""
    cls = COMMANDS.get(suffix)
    if cls is None:
        raise CommandError(WRONG_KIND, f"{suffix}: not a command key (known: {sorted(COMMANDS)})")
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise CommandError(OVERSIZE, f"{suffix}: {len(payload)} bytes > {MAX_PAYLOAD_BYTES}")
    try:
        msg = decode(payload)
    except MessageError as exc:
        raise CommandError(MALFORMED, f"{suffix}: {exc}") from exc
    if not isinstance(msg, cls):
        raise CommandError(WRONG_KIND, f"{suffix}: expected a {cls.KIND} command, got {msg.KIND}")
    return msg


def ack_key(service: str) -> str:
    """Suffix of a service's command answers."""
    return f"{keys.ACK}/{service}"


def answer(svc: Service, suffix: str, cmd: Message | None, reason: str = "") -> None:
    """Publish the answer to one command (accepted when ``reason`` is empty)."""
    svc.publish(
        ack_key(svc.name),
        CommandAck(
            t_ns=gps_now_ns(), source=svc.name, command=suffix,
            command_t_ns=cmd.t_ns if cmd else 0, command_source=cmd.source if cmd else "",
            accepted=not reason, reason=reason,
        ),
    )  # fmt: skip


def receive(
    svc: Service, key: str, payload: bytes, obey: Callable[[Message], str | None]
) -> Message | None:
    """Decode the command on ``key``, run ``obey(cmd)`` (returns a rejection reason or None),
    answer it and count it (``commands`` / ``cmd_rejected``). Returns the obeyed command."""
    suffix = keys.suffix_of(key)
    try:
        cmd = parse(suffix, payload)
    except CommandError as exc:
        svc.count("cmd_rejected")
        svc.reject(exc.reason, key, f"command: {exc}")
        answer(svc, suffix, None, str(exc))
        return None
    try:
        reason = obey(cmd)
    except ValueError as exc:
        reason = str(exc)
    if reason:
        svc.count("cmd_rejected")
        log.warning("%s: %s from %s rejected: %s", svc.name, suffix, cmd.source, reason)
        answer(svc, suffix, cmd, reason)
        return None
    svc.count("commands")
    answer(svc, suffix, cmd)
    return cmd
