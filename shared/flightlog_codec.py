"""Fast msgpack encode/decode of :mod:`shared.messages` for bulk flight-log I/O.

:func:`shared.messages.encode` / :func:`shared.messages.decode` are the reference codec (the wire
layout is defined there). They resolve type hints on every call, which costs ~300 us per decode:
far too slow for a 30-minute flight (~400k messages). This module compiles one encoder/decoder per
message class once and produces **byte-identical** payloads and **equal** messages. Anything the
fast path does not recognise (an int where a float is expected, a non-finite number, a missing
field, a wrong length, an unknown kind...) is handed to the reference codec, so error texts and
acceptance rules are exactly those of :mod:`shared.messages`.

The module also renders each message class as a JSON Schema (stored as the MCAP schema record).
"""

from __future__ import annotations

import dataclasses
import json
import typing
from collections.abc import Callable
from typing import Any

import msgpack
import numpy as np

from shared import messages
from shared.messages import Message, MessageError

# Field categories, derived once from the type hints.
F_INT = "int"
F_FLOAT = "float"
F_STR = "str"
F_BOOL = "bool"
F_VEC = "vec"  # fixed-length tuple of floats
F_VAR = "var"  # variable-length tuple of floats
F_MAP_INT = "map_int"
F_MAP_FLOAT = "map_float"
F_MATRIX = "matrix"


@dataclasses.dataclass(frozen=True)
class FieldSpec:
    """One message field: name, category (``F_*``) and vector length (fixed vectors, else 0)."""

    name: str
    category: str
    length: int = 0


def _category(kind: str, name: str, tp: Any) -> FieldSpec:
    origin = typing.get_origin(tp)
    simple = {int: F_INT, float: F_FLOAT, str: F_STR, bool: F_BOOL}
    if tp in simple:
        return FieldSpec(name, simple[tp])
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return FieldSpec(name, F_VAR)
        return FieldSpec(name, F_VEC, len(args))
    if origin is dict:
        vt = typing.get_args(tp)[1]
        return FieldSpec(name, F_MAP_INT if vt is int else F_MAP_FLOAT)
    if tp is messages.Matrix or origin is np.ndarray:
        return FieldSpec(name, F_MATRIX)
    raise TypeError(f"{kind}.{name}: unsupported field type {tp!r}")


_SPECS: dict[type[Message], tuple[FieldSpec, ...]] = {}


def field_specs(cls: type[Message]) -> tuple[FieldSpec, ...]:
    """The fields of a message class in declaration order (``t_ns`` and ``source`` first)."""
    specs = _SPECS.get(cls)
    if specs is None:
        hints = typing.get_type_hints(cls)
        specs = tuple(_category(cls.KIND, f.name, hints[f.name]) for f in dataclasses.fields(cls))
        _SPECS[cls] = specs
    return specs


def _is_finite_float(x: Any) -> bool:
    return type(x) is float and x - x == 0.0


def _ok_vec(v: Any, n: int, finite: bool) -> bool:
    if type(v) is not list or (n and len(v) != n):
        return False
    if finite:
        return all(type(x) is float and x - x == 0.0 for x in v)
    return all(type(x) is float for x in v)


def _ok_map(v: Any, value_type: type) -> bool:
    if type(v) is not dict:
        return False
    return all(type(k) is str and type(x) is value_type for k, x in v.items())


def _check(spec: FieldSpec, v: Any, finite: bool) -> bool:
    """True when ``v`` is exactly what the reference decoder accepts unchanged (fast path)."""
    c = spec.category
    if c == F_FLOAT:
        return type(v) is float and (not finite or v - v == 0.0)
    if c == F_INT:
        return type(v) is int
    if c == F_STR:
        return type(v) is str
    if c == F_BOOL:
        return type(v) is bool
    if c in (F_VEC, F_VAR):
        return _ok_vec(v, spec.length, finite)
    if c == F_MAP_INT:
        return _ok_map(v, int)
    if c == F_MAP_FLOAT:
        return _ok_map(v, float) and (not finite or all(x - x == 0.0 for x in v.values()))
    return isinstance(v, np.ndarray) and (not finite or bool(np.all(np.isfinite(v))))


def _convert(spec: FieldSpec, v: Any) -> Any:
    return tuple(v) if spec.category in (F_VEC, F_VAR) else v


Decoder = Callable[[dict[str, Any]], Message | None]


_DECODERS: dict[type[Message], Decoder] = {}
_ENCODERS: dict[type[Message], Callable[[Message], bytes]] = {}


def _decoder(cls: type[Message]) -> Decoder:
    dec = _DECODERS.get(cls)
    if dec is None:
        dec = _DECODERS[cls] = _make_decoder(cls)
    return dec


def _make_decoder(cls: type[Message]) -> Decoder:
    specs = field_specs(cls)
    finite = cls.FINITE
    version = cls.SCHEMA_VERSION

    def decode_body(body: dict[str, Any]) -> Message | None:
        if body.get("v") != version:
            return None
        kwargs: dict[str, Any] = {}
        for spec in specs:
            v = body.get(spec.name, _MISSING)
            if not _check(spec, v, finite):
                return None
            kwargs[spec.name] = _convert(spec, v)
        return cls(**kwargs)

    return decode_body


_MISSING = object()


def unpack(payload: bytes) -> Any:
    """msgpack-unpack a payload as the reference decoder does (matrix extension included)."""
    return msgpack.unpackb(payload, raw=False, ext_hook=messages._unpack_ext, strict_map_key=True)


def decode(payload: bytes) -> Message:
    """Decode a payload; same result and same :class:`MessageError` as ``messages.decode``."""
    try:
        body = unpack(payload)
    except Exception:  # let the reference decoder produce the canonical error text
        return messages.decode(payload)
    if type(body) is dict:
        cls = messages.MESSAGE_TYPES.get(body.get("k"))  # type: ignore[arg-type]
        if cls is not None:
            msg = _decoder(cls)(body)
            if msg is not None:
                return msg
    return messages.decode(payload)


def _wire(spec: FieldSpec, v: Any) -> Any:
    c = spec.category
    if c in (F_VEC, F_VAR):
        if type(v) is tuple:
            return [float(x) for x in v]
        raise _FallbackError
    if c == F_MATRIX:
        return messages._to_wire(v)
    return v


def _finite(spec: FieldSpec, wire: Any, msg: Message) -> bool:
    c = spec.category
    if c == F_FLOAT:
        return not isinstance(wire, float) or wire - wire == 0.0
    if c in (F_VEC, F_VAR):
        return all(x - x == 0.0 for x in wire)
    if c == F_MATRIX:
        return bool(np.all(np.isfinite(getattr(msg, spec.name))))
    return True


class _FallbackError(Exception):
    """Internal: value outside the fast path, use the reference encoder."""


def _encoder(cls: type[Message]) -> Callable[[Message], bytes]:
    enc = _ENCODERS.get(cls)
    if enc is None:
        enc = _ENCODERS[cls] = _make_encoder(cls)
    return enc


def _make_encoder(cls: type[Message]) -> Callable[[Message], bytes]:
    specs = field_specs(cls)
    head = {"k": cls.KIND, "v": cls.SCHEMA_VERSION}
    finite = cls.FINITE

    def encode_msg(msg: Message) -> bytes:
        body = dict(head)
        for spec in specs:
            body[spec.name] = _wire(spec, getattr(msg, spec.name))
        if finite and not all(_finite(s, body[s.name], msg) for s in specs):
            raise _FallbackError  # the reference encoder names the non-finite field
        return bytes(msgpack.packb(body, use_bin_type=True))

    return encode_msg


def encode(msg: Message) -> bytes:
    """Encode a message; byte-identical to ``messages.encode``."""
    cls = type(msg)
    if messages.MESSAGE_TYPES.get(cls.KIND) is not cls:
        raise MessageError(f"unregistered message class {cls.__name__} (kind {cls.KIND!r})")
    try:
        return _encoder(cls)(msg)
    except _FallbackError:
        return messages.encode(msg)


_JSON_TYPES: dict[str, dict[str, Any]] = {
    F_INT: {"type": "integer"},
    F_FLOAT: {"type": "number"},
    F_STR: {"type": "string"},
    F_BOOL: {"type": "boolean"},
    F_VAR: {"type": "array", "items": {"type": "number"}},
    F_MAP_INT: {"type": "object", "additionalProperties": {"type": "integer"}},
    F_MAP_FLOAT: {"type": "object", "additionalProperties": {"type": "number"}},
    F_MATRIX: {"description": "msgpack ext type 10: <u4 rows, <u4 cols, rows*cols <f8 row-major"},
}


def json_schema(cls: type[Message]) -> dict[str, Any]:
    """JSON Schema of the msgpack map of one message class (stored in the MCAP schema record)."""
    props: dict[str, Any] = {
        "k": {"const": cls.KIND},
        "v": {"const": cls.SCHEMA_VERSION},
    }
    for spec in field_specs(cls):
        if spec.category == F_VEC:
            props[spec.name] = {
                "type": "array",
                "items": {"type": "number"},
                "minItems": spec.length,
                "maxItems": spec.length,
            }
        else:
            props[spec.name] = dict(_JSON_TYPES[spec.category])
    return {
        "title": cls.KIND,
        "description": (cls.__doc__ or "").strip(),
        "type": "object",
        "properties": props,
        "required": list(props),
    }


def schema_bytes(cls: type[Message]) -> bytes:
    """The MCAP schema data of a message class: its JSON Schema, compact UTF-8 JSON."""
    return json.dumps(json_schema(cls), separators=(",", ":"), sort_keys=True).encode()
