"""Writes real ULog files for the import tests (pyulog only reads files it has parsed).

Follows the ULog format as PX4 documents it: a 16-byte header (magic, version 1, start time),
a flag-bits message, then definitions (``F`` formats ``name:type field;...``, ``I`` info,
``P`` parameters), then the data section (``A`` subscriptions, ``D`` data). Each message is
``uint16 size, uint8 type, payload``; data are packed little-endian without padding.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np

MAGIC = b"ULog\x01\x12\x35"
_CTYPES = {"f": ("float", "f"), "d": ("double", "d"), "b": ("bool", "?")}
_INT = {
    np.dtype(np.uint64): ("uint64_t", "Q"),
    np.dtype(np.int64): ("int64_t", "q"),
    np.dtype(np.int32): ("int32_t", "i"),
    np.dtype(np.uint8): ("uint8_t", "B"),
    np.dtype(np.uint16): ("uint16_t", "H"),
    np.dtype(np.bool_): ("bool", "?"),
    np.dtype(np.float64): ("double", "d"),
    np.dtype(np.float32): ("float", "f"),
}


def _msg(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _fields(table: dict[str, np.ndarray]) -> list[tuple[str, str, int, str]]:
    """(ctype, name, count, struct code) in table order; ``x[i]`` columns become arrays."""
    out: list[tuple[str, str, int, str]] = []
    seen: dict[str, int] = {}
    for col, v in table.items():
        a = np.asarray(v)
        if col == "timestamp":
            ct, code = "uint64_t", "Q"
        elif a.dtype.kind == "f":
            ct, code = "float", "f"  # PX4 logs floats as float32
        elif a.dtype.kind == "b":
            ct, code = "bool", "?"
        else:
            ct, code = _INT.get(a.dtype, ("int32_t", "i"))
        m = re.fullmatch(r"(\w+)\[(\d+)\]", col)
        if m:
            base = m.group(1)
            if base in seen:
                i = seen[base]
                out[i] = (out[i][0], base, out[i][2] + 1, out[i][3])
                continue
            seen[base] = len(out)
            out.append((ct, base, 1, code))
        else:
            out.append((ct, col, 0, code))
    if not out or out[0][1] != "timestamp":
        raise ValueError("the first column must be 'timestamp'")
    return out


def write_ulog(
    path: Path,
    topics: dict[str, dict[str, np.ndarray]],
    params: dict[str, float | int] | None = None,
    info: dict[str, str] | None = None,
) -> None:
    """Write ``topics`` (key ``name`` or ``name:k`` for instance k; columns as pyulog returns
    them, vectors as ``name[i]``), ``params`` (int -> int32_t, float -> float) and ``info``."""
    buf = bytearray(MAGIC + b"\x01" + struct.pack("<Q", 0))
    buf += _msg("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    layouts: dict[str, list[tuple[str, str, int, str]]] = {}
    for key, tab in topics.items():
        name = key.split(":")[0]
        f = _fields(tab)
        if name not in layouts:
            layouts[name] = f
            text = "".join(f"{ct}{f'[{n}]' if n else ''} {fn};" for ct, fn, n, _ in f)
            buf += _msg("F", f"{name}:{text}".encode())
    for k, v in (info or {}).items():
        key = f"char[{len(v)}] {k}".encode()
        buf += _msg("I", bytes([len(key)]) + key + v.encode())
    for k, v in (params or {}).items():
        is_int = isinstance(v, int)
        key = f"{'int32_t' if is_int else 'float'} {k}".encode()
        buf += _msg("P", bytes([len(key)]) + key + struct.pack("<i" if is_int else "<f", v))
    for msg_id, key in enumerate(topics):
        name, _, inst = key.partition(":")
        buf += _msg("A", struct.pack("<BH", int(inst or 0), msg_id) + name.encode())
    for msg_id, (key, tab) in enumerate(topics.items()):
        f = layouts[key.split(":")[0]]
        fmt = "<H" + "".join(f"{max(n, 1)}{code}" for _, _, n, code in f)
        cols = []
        for _, fn, n, _ in f:
            if n:
                cols += [np.asarray(tab[f"{fn}[{i}]"]) for i in range(n)]
            else:
                cols.append(np.asarray(tab[fn]))
        for row in zip(*(c.tolist() for c in cols), strict=True):
            buf += _msg("D", struct.pack(fmt, msg_id, *row))
    path.write_bytes(bytes(buf))
