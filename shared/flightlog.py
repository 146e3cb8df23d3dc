"""VDMNav flight logs: MCAP files with msgpack payloads, one channel per Zenoh key expression.

Format (``docs/log-format.md``): a metadata record ``vdmnav.flight`` (:class:`FlightInfo`), one
schema per message kind (name = ``KIND``, encoding ``jsonschema``), one channel per key
expression ``vdmnav/<vehicle>/<suffix>`` (message encoding ``msgpack``), message log time =
arrival time [GPS ns], publish time = the message's own ``t_ns``.

Writing goes through the ``mcap`` package's :class:`mcap.writer.Writer`; reading scans the file
sequentially (:mod:`shared.flightlog_mcap`) so that a truncated or damaged file keeps everything
readable, and decodes each stream column-wise (:mod:`shared.flightlog_columns`).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Schema
from mcap.writer import CompressionType, IndexType, Writer

from shared import flightlog_codec as codec
from shared import keys
from shared.flightlog_build import Stream, build_streams
from shared.flightlog_info import (
    METADATA_NAME,
    FlightInfo,
    FlightLogError,
    info_to_metadata,
)
from shared.flightlog_mcap import MAGIC, scan_bytes
from shared.messages import MESSAGE_TYPES, Message

__all__ = ["FlightInfo", "FlightLog", "FlightLogError", "FlightLogWriter", "read_flight"]

MESSAGE_ENCODING = "msgpack"
SCHEMA_ENCODING = "jsonschema"
CHUNK_SIZE = 256 * 1024  # bytes before compression; a damaged chunk loses at most this much
#: the summary's indexes: chunk, attachment and metadata indexes, no per-message indexes. The
#: writer holds every chunk's index in memory until ``close`` (the summary is written last), and
#: a message index costs one entry per channel per chunk: with the recorder's flush every 0.5 s
#: that was 1.4 kB per chunk, 0.17 MB a minute of growth (measured in-process: 2 400 flushes of
#: 300 messages on 12 channels; the 30-min soak's recorder +0.12-0.15 MB/min); without them
#: 0.4 kB, 0.05 MB/min, bounded by ``--rotate-min``. Message indexes are optional in MCAP: our
#: reader scans chunks, the ``mcap`` library's and Foxglove's readers seek by chunk index.
INDEX_TYPES = IndexType.ALL & ~IndexType.MESSAGE
MAX_ERRORS = 200  # further problems are counted in one last line


class FlightLogWriter:
    """Write a flight log. Context manager; ``close()`` writes the MCAP summary.

    Thread-safe (one lock), so a recorder may write from several subscriber callbacks."""

    def __init__(
        self,
        path: str | Path,
        info: FlightInfo,
        *,
        vehicle: str = keys.DEFAULT_VEHICLE,
        chunk_size: int = CHUNK_SIZE,
    ) -> None:
        keys.key("x", vehicle)  # validates the vehicle id
        self.path = Path(path)
        self.vehicle = vehicle
        try:
            self._file = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise FlightLogError(f"{self.path}: cannot create: {exc.strerror}") from exc
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                           index_types=INDEX_TYPES)  # fmt: skip
        self._mcap.start(profile="", library="vdmnav")
        self._mcap.add_metadata(METADATA_NAME, info_to_metadata(info, vehicle))
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, str], int] = {}
        self._seq = 0
        self._new_records: list[Schema | Channel] = []  # declared since the last flush
        self._lock = threading.Lock()
        self._closed = False

    def write(self, suffix: str, msg: Message, log_time_ns: int | None = None) -> None:
        """Append ``msg`` to stream ``suffix`` (a ``shared.keys`` suffix).

        ``log_time_ns`` is the arrival time [GPS ns], default ``msg.t_ns``. Any order is fine."""
        if log_time_ns is None:
            if msg.t_ns <= 0:
                raise ValueError(
                    f"{suffix}: {msg.KIND} message has t_ns={msg.t_ns}; "
                    "pass its arrival time as log_time_ns"
                )
            log_time_ns = msg.t_ns
        self.write_payload(suffix, msg.KIND, codec.encode(msg), log_time_ns, max(msg.t_ns, 0))

    def write_payload(
        self, suffix: str, kind: str, payload: bytes, log_time_ns: int, publish_time_ns: int
    ) -> None:
        """Append an already-encoded payload (e.g. as received from Zenoh) of message ``kind``."""
        if kind not in MESSAGE_TYPES:
            raise ValueError(f"{suffix}: unknown message kind {kind!r}")
        if not suffix or suffix.startswith("/"):
            raise ValueError(f"invalid key suffix {suffix!r}")
        if not 0 <= log_time_ns < 2**64 or not 0 <= publish_time_ns < 2**64:
            raise ValueError(f"{suffix}: log/publish time out of range ({log_time_ns})")
        with self._lock:
            if self._closed:
                raise FlightLogError(f"{self.path}: write after close")
            cid = self._channel(suffix, kind)
            self._mcap.add_message(cid, log_time_ns, payload, publish_time_ns, self._seq)
            self._seq = (self._seq + 1) & 0xFFFFFFFF

    def _channel(self, suffix: str, kind: str) -> int:
        cid = self._channels.get((suffix, kind))
        if cid is None:
            sid = self._schemas.get(kind)
            if sid is None:
                cls = MESSAGE_TYPES[kind]
                data = codec.schema_bytes(cls)
                sid = self._mcap.register_schema(kind, SCHEMA_ENCODING, data)
                self._schemas[kind] = sid
                self._new_records.append(Schema(sid, data, SCHEMA_ENCODING, kind))
            topic = keys.key(suffix, self.vehicle)
            meta = {"kind": kind}
            cid = self._mcap.register_channel(topic, MESSAGE_ENCODING, sid, meta)
            self._channels[(suffix, kind)] = cid
            self._new_records.append(Channel(cid, topic, MESSAGE_ENCODING, meta, sid))
        return cid

    def flush(self) -> None:
        """Write the open chunk (and everything buffered) to the file now: a process killed
        afterwards loses nothing written before (``vdmnav log repair`` restores the summary).
        An ``OSError`` (e.g. ENOSPC) propagates; the writer is then to be abandoned."""
        with self._lock:
            if not self._closed:
                self._mcap.flush()
                self._redeclare()

    def _redeclare(self) -> None:
        """After a flush (at a record boundary): the schemas and channels first declared in the
        chunks just written, again as standalone records, so that a damaged chunk costs only
        its own messages (a reader keeps a channel wherever its record appears)."""
        if not self._new_records:
            return
        rb = RecordBuilder()
        for rec in self._new_records:
            rec.write(rb)
        self._new_records = []
        self._file.write(rb.end())
        self._file.flush()

    def abandon(self) -> None:
        """Close the file without a summary after a write error (what was flushed stays
        readable); never raises."""
        with self._lock:
            self._closed = True
            with contextlib.suppress(OSError):
                self._file.close()

    def close(self) -> None:
        """Write the summary and close the file (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                if self._new_records:  # channels of the last chunks, again before the summary
                    self._mcap.flush()
                    self._redeclare()
                self._mcap.finish()
            finally:
                self._file.close()

    def __enter__(self) -> FlightLogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class FlightLog:
    """A flight log read into memory (see :func:`read_flight`).

    Attributes: ``info`` (:class:`FlightInfo`), ``errors`` (problems found, each naming where),
    ``path``, ``vehicle`` (the vehicle whose streams were read), ``vehicles`` (all seen),
    ``complete`` (the file ended properly)."""

    def __init__(
        self, path: Path, info: FlightInfo, vehicle: str, streams: dict[str, Stream]
    ) -> None:
        self.path = path
        self.info = info
        self.vehicle = vehicle
        self.vehicles: list[str] = []
        self.errors: list[str] = []
        self.complete = False
        self._streams = streams

    def suffixes(self) -> list[str]:
        """Key suffixes of the streams present, sorted."""
        return sorted(self._streams)

    def kind(self, suffix: str) -> str:
        """Message kind of a stream ("" if it mixes kinds)."""
        return self._get(suffix).kind

    def count(self, suffix: str) -> int:
        """Number of messages of a stream (0 if absent)."""
        s = self._streams.get(suffix)
        return 0 if s is None else len(s.log_time_ns)

    def _get(self, suffix: str) -> Stream:
        s = self._streams.get(suffix)
        if s is None:
            raise KeyError(f"{self.path}: no stream {suffix!r} (has {', '.join(self.suffixes())})")
        return s

    def stream(self, suffix: str) -> list[Message]:
        """All messages of one stream in log-time order (a new list; messages are shared)."""
        return list(self._get(suffix).messages())

    def log_times(self, suffix: str) -> np.ndarray:
        """Log (arrival) times [GPS ns] of one stream, (N,) int64, ascending."""
        return self._get(suffix).log_time_ns.copy()

    def messages(self, suffixes: Iterable[str] | None = None) -> Iterator[tuple[str, int, Message]]:
        """(suffix, log_time_ns, message) of the chosen streams (default all; absent suffixes
        are ignored) in log-time order; equal times keep the order they were written in."""
        names = self.suffixes() if suffixes is None else [s for s in suffixes if s in self._streams]
        names = list(dict.fromkeys(names))
        if not names:
            return
        streams = [self._streams[n] for n in names]
        times = np.concatenate([s.log_time_ns for s in streams])
        order = np.concatenate([s.order for s in streams])
        which = np.concatenate([np.full(len(s.log_time_ns), i) for i, s in enumerate(streams)])
        pos = np.concatenate([np.arange(len(s.log_time_ns)) for s in streams])
        idx = np.lexsort((order, times))
        lists = [s.messages() for s in streams]
        for w, p, t in zip(
            which[idx].tolist(), pos[idx].tolist(), times[idx].tolist(), strict=True
        ):
            yield names[w], t, lists[w][p]

    def arrays(self, suffix: str) -> dict[str, np.ndarray]:
        """Columns of one stream in log-time order: ``"log_time_ns"`` (N,) int64 and every
        message field (``"t_ns"`` (N,) int64, floats (N,), vectors (N, k), strings (N,) str,
        maps (N,) object, matrices (N, r, c)). Arrays are read-only views of the log."""
        s = self._get(suffix)
        if s.columns is None:
            raise FlightLogError(f"{self.path}: stream {suffix!r} mixes message kinds")
        out: dict[str, np.ndarray] = {"log_time_ns": s.log_time_ns}
        for name, col in s.columns.data.items():
            out[name] = _as_array(self.path, suffix, name, col)
        for a in out.values():
            a.flags.writeable = False
        return out


def _as_array(path: Path, suffix: str, name: str, col: Any) -> np.ndarray:
    if isinstance(col, np.ndarray):
        return col
    if not col or isinstance(col[0], str):
        return np.array(col, dtype=str)
    if isinstance(col[0], np.ndarray):
        shapes = {c.shape for c in col}
        if len(shapes) == 1:
            return np.stack(col)
    elif isinstance(col[0], tuple):
        raise FlightLogError(
            f"{path}: stream {suffix!r} field {name!r} has rows of differing "
            "lengths; use stream() instead of arrays()"
        )
    out = np.empty(len(col), dtype=object)
    out[:] = col
    return out


def read_flight(path: str | Path, *, vehicle: str | None = None) -> FlightLog:
    """Read a flight log (all streams of one vehicle: ``vehicle``, else the writer's).

    A truncated or damaged file keeps everything readable and lists the problems in
    ``.errors``; raises :class:`FlightLogError` (naming the file) if nothing is readable."""
    p = Path(path)
    try:
        buf = p.read_bytes()
    except OSError as exc:
        raise FlightLogError(f"{p}: cannot read: {exc.strerror}") from exc
    if len(buf) < len(MAGIC) or not buf.startswith(MAGIC):
        what = "empty file" if not buf else "no MCAP magic at the start"
        raise FlightLogError(f"{p}: not a flight log (MCAP) file: {what}")
    scan = scan_bytes(buf, str(p))
    built = build_streams(str(p), scan, vehicle)
    info = built.info
    if info is None:
        if not built.streams:
            raise FlightLogError(
                f"{p}: nothing readable: "
                + "; ".join(scan.errors[:3] or ["no flight metadata and no messages"])
            )
        t = np.concatenate([s.log_time_ns for s in built.streams.values()])
        t0 = int(t.min())
        info = FlightInfo("unknown", "unknown", t0, (int(t.max()) - t0) * 1e-9, ())
    log = FlightLog(p, info, built.vehicle, built.streams)
    log.vehicles = built.vehicles
    log.complete = scan.complete
    log.errors = _capped(built.errors)
    return log


def _capped(errors: list[str]) -> list[str]:
    if len(errors) <= MAX_ERRORS:
        return errors
    return errors[:MAX_ERRORS] + [f"... and {len(errors) - MAX_ERRORS} more problems"]
