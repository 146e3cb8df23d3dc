"""Every message type round-trips through msgpack; bad payloads are rejected with a clear error."""

from __future__ import annotations

import dataclasses
import typing

import msgpack
import numpy as np
import pytest

from shared import messages as m


def _example(cls: type[m.Message]) -> m.Message:
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, typing.Any] = {}
    for i, f in enumerate(dataclasses.fields(cls)):
        tp = hints[f.name]
        origin = typing.get_origin(tp)
        if tp is int:
            kwargs[f.name] = 1_700_000_000_000_000_000 + i
        elif tp is float:
            kwargs[f.name] = 0.5 + i
        elif tp is str:
            kwargs[f.name] = f"s{i}"
        elif tp is bool:
            kwargs[f.name] = True
        elif origin is tuple:
            args = typing.get_args(tp)
            n = 5 if args[-1] is Ellipsis else len(args)
            kwargs[f.name] = tuple(float(k) + 0.25 for k in range(n))
        elif origin is dict:
            kwargs[f.name] = {"a": 1, "b": 2} if typing.get_args(tp)[1] is int else {"x": 1.5}
        else:
            kwargs[f.name] = np.arange(6, dtype=float).reshape(2, 3)
    return cls(**kwargs)


@pytest.mark.parametrize("cls", list(m.MESSAGE_TYPES.values()), ids=lambda c: c.KIND)
def test_round_trip(cls: type[m.Message]) -> None:
    msg = _example(cls)
    back = m.decode(m.encode(msg))
    assert type(back) is cls
    assert back == msg
    if isinstance(msg, m.MatrixMessage):
        assert isinstance(back, m.MatrixMessage)
        assert np.array_equal(back.value, msg.value)


def test_unknown_kind_and_version() -> None:
    with pytest.raises(m.MessageError, match="unknown message kind 'nope'"):
        m.decode(msgpack.packb({"k": "nope", "v": 1}))
    payload = msgpack.unpackb(m.encode(_example(m.ImuSample)))
    payload["v"] = 99
    with pytest.raises(m.MessageError, match="imu: unsupported schema version 99"):
        m.decode(msgpack.packb(payload))


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda d: d.pop("f_b"), "missing field 'f_b'"),
        (lambda d: d.__setitem__("f_b", [1.0, 2.0]), "expected 3 elements"),
        (lambda d: d.__setitem__("t_ns", 1.5), r"imu.t_ns: expected an integer"),
        (lambda d: d.__setitem__("dt_s", "x"), r"imu.dt_s: expected a number"),
        (lambda d: d.__setitem__("omega_b", [0.0, float("nan"), 0.0]), "non-finite"),
    ],
)
def test_malformed_fields(mutate: typing.Any, match: str) -> None:
    payload = msgpack.unpackb(m.encode(_example(m.ImuSample)))
    mutate(payload)
    with pytest.raises(m.MessageError, match=match):
        m.decode(msgpack.packb(payload))


def test_garbage_bytes() -> None:
    for junk in (b"", b"\xc1", b"\x93\x01\x02\x03", bytes(range(40))):
        with pytest.raises(m.MessageError):
            m.decode(junk)


def test_matrix_extension_layout() -> None:
    mat = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    raw = msgpack.unpackb(m.encode(m.MatrixMessage(1, "s", "P", mat)))
    ext = raw["value"]
    assert ext.code == m.MATRIX_EXT_TYPE
    assert ext.data[:8] == (3).to_bytes(4, "little") + (2).to_bytes(4, "little")
    assert np.frombuffer(ext.data[8:], "<f8").tolist() == [1, 2, 3, 4, 5, 6]
