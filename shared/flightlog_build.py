"""From scanned MCAP records to decoded, log-time-sorted streams (one per key suffix)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared import keys
from shared.flightlog_columns import Columns, decode_stream, messages_from_columns
from shared.flightlog_info import METADATA_NAME, FlightInfo, FlightLogError, info_from_metadata
from shared.flightlog_mcap import ScanResult
from shared.messages import Message

MESSAGE_ENCODING = "msgpack"


@dataclass
class Stream:
    """One stream, rows sorted by (log time, file order)."""

    kind: str  # "" when the stream mixes kinds
    log_time_ns: np.ndarray  # (N,) int64
    order: np.ndarray  # (N,) int64 position of each row in the file
    columns: Columns | None
    msgs: list[Message] | None

    def messages(self) -> list[Message]:
        """The message objects (built from the columns on first use)."""
        if self.msgs is None:
            assert self.columns is not None
            self.msgs = messages_from_columns(self.columns)
        return self.msgs


@dataclass
class Built:
    """Result of :func:`build_streams`."""

    info: FlightInfo | None
    vehicle: str
    vehicles: list[str]
    streams: dict[str, Stream]
    errors: list[str]


def _info(name: str, scan: ScanResult, errors: list[str]) -> tuple[FlightInfo | None, str]:
    for meta in scan.metadata:
        if meta.name == METADATA_NAME:
            try:
                return info_from_metadata(dict(meta.metadata), name)
            except FlightLogError as exc:
                errors.append(str(exc))
                return None, ""
    errors.append(f"{name}: no {METADATA_NAME!r} metadata record (flight info unknown)")
    return None, ""


def _channels(name: str, scan: ScanResult, errors: list[str]) -> dict[int, tuple[str, str]]:
    """Channel id -> (vehicle, suffix) of the readable VDMNav channels."""
    out: dict[int, tuple[str, str]] = {}
    for cid, ch in sorted(scan.channels.items()):
        if ch.message_encoding != MESSAGE_ENCODING:
            errors.append(
                f"{name}: channel {ch.topic!r} has message encoding "
                f"{ch.message_encoding!r}, not {MESSAGE_ENCODING!r}; skipped"
            )
            continue
        try:
            suffix = keys.suffix_of(ch.topic)
        except ValueError:
            errors.append(f"{name}: channel {ch.topic!r} is not a VDMNav key expression; skipped")
            continue
        out[cid] = (ch.topic.split("/")[1], suffix)
    return out


def _sorted(stream: Stream) -> Stream:
    idx = np.lexsort((stream.order, stream.log_time_ns))
    if np.array_equal(idx, np.arange(len(idx))):
        return stream
    cols = stream.columns
    if cols is not None:
        data = {
            k: v[idx] if isinstance(v, np.ndarray) else [v[i] for i in idx.tolist()]
            for k, v in cols.data.items()
        }
        cols = Columns(cols.cls, cols.n, data)
    msgs = None if stream.msgs is None else [stream.msgs[i] for i in idx.tolist()]
    return Stream(stream.kind, stream.log_time_ns[idx], stream.order[idx], cols, msgs)


def _decode(
    name: str,
    topic: str,
    times: list[int],
    order: list[int],
    payloads: list[bytes],
    errors: list[str],
) -> Stream | None:
    def where(i: int) -> str:
        return f"{name}: {topic} message #{i} (log time {times[i]} ns)"

    kept, cols, msgs, errs = decode_stream(payloads, where)
    errors.extend(errs)
    if not kept:
        return None
    t = np.array(times, dtype=np.int64)[kept]
    o = np.array(order, dtype=np.int64)[kept]
    kind = cols.cls.KIND if cols is not None else ""
    return _sorted(Stream(kind, t, o, cols, msgs))


def build_streams(name: str, scan: ScanResult, vehicle: str | None) -> Built:
    """Group the scanned messages by key suffix (of one vehicle), decode and sort them."""
    errors = list(scan.errors)
    if not scan.complete and not scan.errors:
        errors.append(f"{name}: file ends without a data-end record (recording interrupted?)")
    info, meta_vehicle = _info(name, scan, errors)
    chans = _channels(name, scan, errors)
    vehicles = sorted({v for v, _ in chans.values()})
    chosen = vehicle or meta_vehicle or (vehicles[0] if vehicles else keys.DEFAULT_VEHICLE)
    groups: dict[str, tuple[list[int], list[int], list[bytes]]] = {}
    for cid, (times, order, payloads) in scan.by_channel.items():
        ch = chans.get(cid)
        if ch is None:
            if cid not in scan.channels:
                errors.append(f"{name}: {len(times)} messages on undeclared channel id {cid}")
            continue
        if ch[0] != chosen:
            continue
        g = groups.setdefault(ch[1], ([], [], []))
        g[0].extend(times)
        g[1].extend(order)
        g[2].extend(payloads)
    if vehicle and vehicles and vehicle not in vehicles:
        errors.append(f"{name}: no streams of vehicle {vehicle!r} (has {', '.join(vehicles)})")
    streams: dict[str, Stream] = {}
    for suffix in sorted(groups):
        times, order, payloads = groups[suffix]
        s = _decode(name, keys.key(suffix, chosen), times, order, payloads, errors)
        if s is not None:
            streams[suffix] = s
    return Built(info, chosen, vehicles, streams, errors)
