"""Writes ArduPilot DataFlash (``.bin``) logs for the import tests, following the documented
format: every record is ``0xA3 0x95 <type>`` then the packed fields; type 128 (FMT) records
``<BB4s16s64s`` (type, length incl. header, name, format chars, column names) declare the rest."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

CODES = {"Q": "Q", "B": "B", "H": "H", "I": "I", "f": "f", "L": "i", "e": "i", "N": "16s"}
SCALE = {"L": 1e7, "e": 100.0}


class DataFlash:
    """Collects records; :meth:`write` saves them."""

    def __init__(self) -> None:
        self.buf = bytearray()
        self.fmts: dict[str, tuple[int, str, list[str]]] = {}

    def fmt(self, name: str, fmt: str, cols: str) -> None:
        t = 129 + len(self.fmts)
        st = "<" + "".join(CODES[c] for c in fmt)
        length = 3 + struct.calcsize(st)
        self.buf += b"\xa3\x95\x80" + struct.pack(
            "<BB4s16s64s", t, length, name.encode(), fmt.encode(), cols.encode()
        )
        self.fmts[name] = (t, fmt, cols.split(","))

    def rec(self, name: str, **values: Any) -> None:
        t, fmt, cols = self.fmts[name]
        out = []
        for c, col in zip(fmt, cols, strict=True):
            v = values[col]
            if c in SCALE:
                v = int(round(v * SCALE[c]))
            elif c == "N":
                v = str(v).encode()
            out.append(v)
        self.buf += (
            b"\xa3\x95" + bytes([t]) + struct.pack("<" + "".join(CODES[c] for c in fmt), *out)
        )

    def write(self, path: Path) -> None:
        path.write_bytes(bytes(self.buf))
