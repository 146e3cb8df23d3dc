"""Damage-tolerant sequential scan of an MCAP file (the container of VDMNav flight logs).

The reader never trusts the summary section: it walks the data section record by record
(MCAP spec: ``<opcode u8><length u64><body>``), so a file cut short (a recorder killed mid-flight)
or with a corrupt region still yields every record before the damage. A chunk that fails its CRC
or does not decompress is dropped and reported; after a record whose framing is broken, the scan
resynchronises on the next plausible chunk record (chunk header fields checked, CRC verified).

Schema, channel and metadata records are parsed with the ``mcap`` package's record classes;
message records inside chunks are parsed with ``struct`` directly (the ``mcap`` stream reader
builds one Python object per record, several times slower).
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Metadata, Schema

MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
_KNOWN = {int(op) for op in Opcode}


@dataclass
class ScanResult:
    """Everything readable from one MCAP file."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    # channel id -> ([log time ns], [file order index], [payload])
    by_channel: dict[int, tuple[list[int], list[int], list[bytes]]] = field(default_factory=dict)
    n_messages: int = 0
    errors: list[str] = field(default_factory=list)
    complete: bool = False  # reached the data-end / footer record


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return bytes(zstandard.ZstdDecompressor().decompress(data, max_output_size=size))
    if compression == "lz4":
        import lz4.frame  # type: ignore[import-untyped]

        return bytes(lz4.frame.decompress(data))
    raise ValueError(f"unsupported chunk compression {compression!r}")


def _chunk_records(buf: bytes, pos: int, end: int) -> tuple[int, int, int, str, bytes]:
    """Parse a chunk body ``buf[pos:end]``: (start, end, size, crc, compression, compressed)."""
    start_t, end_t, size, crc, clen = _CHUNK_HEAD.unpack_from(buf, pos)
    p = pos + _CHUNK_HEAD.size
    if clen > 8 or p + clen + 8 > end:
        raise ValueError("bad chunk header")
    compression = buf[p : p + clen].decode("ascii")
    p += clen
    (dlen,) = struct.unpack_from("<Q", buf, p)
    p += 8
    if p + dlen != end:
        raise ValueError(f"chunk data length {dlen} does not match the record length")
    del start_t, end_t
    return size, crc, p, compression, buf[p:end]


class Scanner:
    """Walk the records of one MCAP byte string into a :class:`ScanResult`."""

    def __init__(self, buf: bytes, name: str) -> None:
        self.buf = buf
        self.name = name
        self.out = ScanResult()

    def error(self, text: str) -> None:
        self.out.errors.append(f"{self.name}: {text}")

    def scan(self) -> ScanResult:
        buf = self.buf
        pos = len(MAGIC)
        n = len(buf)
        while pos < n:
            if pos + _HEAD.size > n:
                self.error(f"truncated at byte {pos} (incomplete record header)")
                break
            opcode, length = _HEAD.unpack_from(buf, pos)
            body = pos + _HEAD.size
            if opcode not in _KNOWN or body + length > n:
                what = (
                    f"record at byte {pos} (opcode 0x{opcode:02x}) runs past the end of the file"
                    if opcode in _KNOWN
                    else f"invalid record opcode 0x{opcode:02x} at byte {pos}"
                )
                nxt = self.resync(pos + 1)
                if nxt is None:
                    self.error(f"{what}; nothing readable after it (file truncated or corrupt)")
                    break
                self.error(f"{what}; skipped {nxt - pos} corrupt bytes up to byte {nxt}")
                pos = nxt
                continue
            if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                self.out.complete = True
                break
            if self.record(opcode, buf, body, body + length, pos):
                pos = body + length
            else:  # the length field itself may be damaged: look for the next good chunk
                nxt = self.resync(pos + 1)
                pos = nxt if nxt is not None and nxt < body + length else body + length
        return self.out

    def resync(self, start: int) -> int | None:
        """Offset of the next plausible chunk record after ``start`` (CRC-checked), or None."""
        buf = self.buf
        pat = bytes([Opcode.CHUNK])
        p = buf.find(pat, start)
        while p >= 0:
            if p + _HEAD.size + _CHUNK_HEAD.size <= len(buf):
                _, length = _HEAD.unpack_from(buf, p)
                body = p + _HEAD.size
                if body + length <= len(buf):
                    try:
                        size, crc, _, comp, data = _chunk_records(buf, body, body + length)
                        raw = _decompress(comp, data, size)
                        if len(raw) == size and (crc == 0 or zlib.crc32(raw) == crc):
                            return p
                    except Exception:  # not a chunk: keep searching
                        pass
            p = buf.find(pat, p + 1)
        return None

    def record(self, opcode: int, buf: bytes, body: int, end: int, pos: int) -> bool:
        """Parse one record; False (and an error noted) if it is damaged."""
        try:
            if opcode == Opcode.CHUNK:
                self.chunk(buf, body, end, pos)
            elif opcode == Opcode.MESSAGE:
                self.message(buf, body, end)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA):
                self.small(opcode, buf[body:end])
        except Exception as exc:  # a damaged record must not stop the scan
            name = Opcode(opcode).name.lower()
            self.error(f"{name} record at byte {pos} unreadable ({exc}); skipped")
            return False
        return True

    def small(self, opcode: int, body: bytes) -> None:
        stream = ReadDataStream(BytesIO(body))
        if opcode == Opcode.SCHEMA:
            s = Schema.read(stream)
            self.out.schemas[s.id] = s
        elif opcode == Opcode.CHANNEL:
            c = Channel.read(stream)
            self.out.channels[c.id] = c
        else:
            self.out.metadata.append(Metadata.read(stream))

    def message(self, buf: bytes, body: int, end: int) -> None:
        cid, _seq, log_time, _pub = _MSG.unpack_from(buf, body)
        self._add(cid, log_time, buf[body + _MSG.size : end])

    def _add(self, cid: int, log_time: int, data: bytes) -> None:
        lists = self.out.by_channel.get(cid)
        if lists is None:
            lists = self.out.by_channel[cid] = ([], [], [])
        lists[0].append(log_time)
        lists[1].append(self.out.n_messages)
        lists[2].append(data)
        self.out.n_messages += 1

    def chunk(self, buf: bytes, body: int, end: int, pos: int) -> None:
        size, crc, _, comp, data = _chunk_records(buf, body, end)
        raw = _decompress(comp, data, size)
        if len(raw) != size:
            raise ValueError(f"decompressed to {len(raw)} bytes, header says {size}")
        if crc and zlib.crc32(raw) != crc:
            raise ValueError("CRC mismatch (corrupt data)")
        p = 0
        n = len(raw)
        add = self._add
        unpack_head = _HEAD.unpack_from
        unpack_msg = _MSG.unpack_from
        while p < n:
            opcode, length = unpack_head(raw, p)
            b = p + 9
            p = b + length
            if p > n:
                raise ValueError(f"inner record at chunk offset {b - 9} overruns the chunk")
            if opcode == 0x05:
                cid, _seq, log_time, _pub = unpack_msg(raw, b)
                add(cid, log_time, raw[b + 22 : p])
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                self.small(opcode, raw[b:p])


def scan_bytes(buf: bytes, name: str) -> ScanResult:
    """Scan an MCAP file's bytes (``name`` labels error texts). Magic must be checked first."""
    return Scanner(buf, name).scan()
