"""``vdmnav log repair FILE``: rewrite the intact records of a damaged or unfinished flight log
(a recorder killed with SIGKILL, a full disk) as a new, complete MCAP file.

The file is scanned as :func:`shared.flightlog.read_flight` does (:mod:`shared.flightlog_mcap`:
damaged records and chunks are skipped and reported); the schemas, channels and metadata found
and every readable message (file order, log time kept, publish time = the message's own
``t_ns`` as the recorder writes it, the log time when it does not decode) go into ``OUT``
through the ``mcap`` writer, which adds the chunk indexes and summary that seeking readers need.
"""

from __future__ import annotations

import argparse
import heapq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer

from shared.flightlog import CHUNK_SIZE, INDEX_TYPES
from shared.flightlog_info import FlightLogError
from shared.flightlog_mcap import MAGIC, scan_bytes
from shared.messages import MessageError

try:
    from shared.flightlog_codec import decode
except ImportError:  # pragma: no cover
    from shared.messages import decode


@dataclass
class RepairReport:
    """What a repair kept and skipped."""

    messages: int = 0
    channels: int = 0
    was_complete: bool = False  # the input already had its data-end record
    problems: list[str] = field(default_factory=list)


def repair(src: Path, out: Path) -> RepairReport:
    """Write the readable content of ``src`` into a new MCAP ``out`` (see module doc)."""
    if src.resolve() == out.resolve():
        raise FlightLogError(f"{src}: repair writes a new file: give another output path")
    try:
        buf = src.read_bytes()
    except OSError as exc:
        raise FlightLogError(f"{src}: cannot read: {exc.strerror}") from exc
    if not buf.startswith(MAGIC):
        raise FlightLogError(f"{src}: not a flight log (MCAP) file: no MCAP magic at the start")
    scan = scan_bytes(buf, str(src))
    if not scan.by_channel and not scan.metadata:
        raise FlightLogError(f"{src}: nothing readable: " + "; ".join(scan.errors[:3]))
    rep = RepairReport(was_complete=scan.complete, problems=list(scan.errors))
    try:
        f = open(out, "wb")  # noqa: SIM115 (closed below)
    except OSError as exc:
        raise FlightLogError(f"{out}: cannot create: {exc.strerror}") from exc
    with f:
        w = Writer(
            f, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD, index_types=INDEX_TYPES
        )
        w.start(profile="", library="vdmnav log repair")
        for m in scan.metadata:
            w.add_metadata(m.name, m.metadata)
        sids = {
            sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in scan.schemas.items()
        }
        cids: dict[int, int] = {}
        for cid, c in scan.channels.items():
            if cid in scan.by_channel:
                cids[cid] = w.register_channel(c.topic, c.message_encoding,
                                               sids.get(c.schema_id, 0), c.metadata)  # fmt: skip
        orphans = sorted(set(scan.by_channel) - set(cids))
        if orphans:  # their channel record was in a damaged part of the file
            rep.problems.append(f"{src}: messages of undeclared channels {orphans} dropped")
        streams: list[Any] = [
            zip(order, [cid] * len(order), times, payloads, strict=True)
            for cid, (times, order, payloads) in scan.by_channel.items()
            if cid in cids
        ]
        for seq, (_, cid, log_ns, payload) in enumerate(heapq.merge(*streams)):
            try:
                pub = max(int(decode(payload).t_ns), 0)
            except (MessageError, ValueError, TypeError, AttributeError):
                pub = log_ns
            w.add_message(cids[cid], log_ns, payload, pub, seq & 0xFFFFFFFF)
            rep.messages += 1
        rep.channels = len(cids)
        w.finish()
    return rep


def add_parser(subparsers: Any) -> None:
    """``vdmnav log repair``."""
    p = subparsers.add_parser("log", help="flight log tools (repair)")
    sub = p.add_subparsers(dest="log_command", metavar="ACTION", required=True)
    r = sub.add_parser("repair", help="rewrite the intact records of a damaged log as a new MCAP")
    r.add_argument("file", type=Path, help="damaged or unfinished flight log (.mcap)")
    r.add_argument("-o", "--output", type=Path, help="repaired log (default FILE.repaired.mcap)")
    r.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry of ``vdmnav log repair``."""
    src: Path = args.file
    out: Path = args.output or src.with_name(f"{src.stem}.repaired{src.suffix}")
    rep = repair(src, out)
    state = "complete" if rep.was_complete else "unfinished"
    first = f" (first: {rep.problems[0]})" if rep.problems else ""
    print(f"{out}: {rep.messages} messages on {rep.channels} channels from the {state} {src}; "
          f"{len(rep.problems)} problems{first}")  # fmt: skip
    return 0
