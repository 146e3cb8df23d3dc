"""Column-wise decoding of one flight-log stream (all payloads of one channel at once).

A 30-minute flight holds ~400k messages; decoding them one object at a time is the slow part
of reading a log. Here the payloads of a stream are msgpack-unpacked, then each field is checked
and converted for the whole stream with C-speed type-set checks and numpy. The acceptance rules
are those of :func:`shared.messages.decode`: if any check fails, the stream is decoded row by row
with the (equivalent) codec of :mod:`shared.flightlog_codec`, each bad row reported and dropped.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from shared import flightlog_codec as codec
from shared.flightlog_codec import FieldSpec
from shared.messages import MESSAGE_TYPES, Message, MessageError

_NUM = {float, int}


@dataclass
class Columns:
    """Decoded stream of one message kind: ``data[name]`` is a numpy array (numbers, bools,
    rectangular vectors: shape (N,) or (N, k)) or a list of N Python values (strings, maps,
    matrices, ragged vectors)."""

    cls: type[Message]
    n: int
    data: dict[str, Any]


class _SlowError(Exception):
    """Internal: the fast column path cannot vouch for this stream."""


def _types(vals: list[Any]) -> set[type]:
    return set(map(type, vals))


def _floats(vals: list[Any], finite: bool) -> np.ndarray:
    if not _types(vals) <= _NUM:
        raise _SlowError
    arr = np.array(vals, dtype=np.float64)
    if finite and not np.all(np.isfinite(arr)):
        raise _SlowError
    return arr


def _vectors(vals: list[Any], n: int, finite: bool) -> Any:
    if _types(vals) != {list}:
        raise _SlowError
    lengths = set(map(len, vals))
    if n and lengths != {n}:
        raise _SlowError
    flat = list(itertools.chain.from_iterable(vals))
    if not _types(flat) <= _NUM:
        raise _SlowError
    arr = np.array(flat, dtype=np.float64)
    if finite and not np.all(np.isfinite(arr)):
        raise _SlowError
    if len(lengths) == 1:
        (k,) = lengths
        return arr.reshape(len(vals), k)
    return [tuple(map(float, v)) for v in vals]


def _column(spec: FieldSpec, vals: list[Any], finite: bool) -> Any:
    c = spec.category
    if c == codec.F_FLOAT:
        return _floats(vals, finite)
    if c in (codec.F_VEC, codec.F_VAR):
        return _vectors(vals, spec.length, finite)
    if c == codec.F_INT:
        if _types(vals) != {int}:
            raise _SlowError
        try:
            return np.array(vals, dtype=np.int64)
        except OverflowError as exc:
            raise _SlowError from exc
    if c == codec.F_BOOL:
        if _types(vals) != {bool}:
            raise _SlowError
        return np.array(vals, dtype=bool)
    if c == codec.F_STR:
        if _types(vals) != {str}:
            raise _SlowError
        return vals
    if not all(codec._check(spec, v, finite) for v in vals):
        raise _SlowError
    return vals


def _fast(bodies: list[Any]) -> Columns:
    if not bodies or _types(bodies) != {dict}:
        raise _SlowError
    kinds = {b.get("k") for b in bodies}
    if len(kinds) != 1:
        raise _SlowError
    cls = MESSAGE_TYPES.get(next(iter(kinds)))  # type: ignore[arg-type]
    if cls is None or {b.get("v") for b in bodies} != {cls.SCHEMA_VERSION}:
        raise _SlowError
    data = {
        spec.name: _column(spec, [b.get(spec.name) for b in bodies], cls.FINITE)
        for spec in codec.field_specs(cls)
    }
    return Columns(cls, len(bodies), data)


def _unpack_all(payloads: list[bytes]) -> list[Any]:
    out: list[Any] = []
    unpack = codec.unpack
    for p in payloads:
        try:
            out.append(unpack(p))
        except Exception:  # noqa: BLE001 - reported by the row-wise path
            out.append(None)
    return out


def columns_from_messages(msgs: list[Message]) -> Columns:
    """Columns of a non-empty list of messages of one class."""
    cls = type(msgs[0])
    data: dict[str, Any] = {}
    for spec in codec.field_specs(cls):
        vals = [getattr(m, spec.name) for m in msgs]
        c = spec.category
        if c == codec.F_FLOAT:
            data[spec.name] = np.array(vals, dtype=np.float64)
        elif c == codec.F_VEC or (c == codec.F_VAR and len(set(map(len, vals))) == 1):
            data[spec.name] = np.array(vals, dtype=np.float64).reshape(len(vals), len(vals[0]))
        elif c == codec.F_INT:
            data[spec.name] = np.array(vals, dtype=np.int64)
        elif c == codec.F_BOOL:
            data[spec.name] = np.array(vals, dtype=bool)
        else:
            data[spec.name] = vals
    return Columns(cls, len(msgs), data)


def decode_stream(
    payloads: list[bytes], where: Callable[[int], str]
) -> tuple[list[int], Columns | None, list[Message] | None, list[str]]:
    """Decode the payloads of one stream.

    Returns (indices of the rows kept, columns or None if the stream mixes kinds, messages if
    they were built on the way (else None: build them with :func:`messages_from_columns`),
    errors). ``where(i)`` names row ``i`` in error texts."""
    bodies = _unpack_all(payloads)
    try:
        return list(range(len(payloads))), _fast(bodies), None, []
    except _SlowError:
        pass
    kept: list[int] = []
    msgs: list[Message] = []
    errors: list[str] = []
    for i, p in enumerate(payloads):
        try:
            msgs.append(codec.decode(p))
            kept.append(i)
        except MessageError as exc:
            errors.append(f"{where(i)}: undecodable payload: {exc}")
    if msgs and len({type(m) for m in msgs}) == 1:
        return kept, columns_from_messages(msgs), msgs, errors
    return kept, None, msgs, errors


def _rows(spec: FieldSpec, col: Any) -> list[Any]:
    if isinstance(col, np.ndarray):
        vals = col.tolist()
        if spec.category in (codec.F_VEC, codec.F_VAR):
            return [tuple(v) for v in vals]
        return list(vals)
    return list(col)


def messages_from_columns(cols: Columns) -> list[Message]:
    """Message objects of a decoded stream (equal to what ``messages.decode`` gives)."""
    specs = codec.field_specs(cols.cls)
    rows = [_rows(s, cols.data[s.name]) for s in specs]
    cls = cols.cls
    return [cls(*r) for r in zip(*rows, strict=True)]
