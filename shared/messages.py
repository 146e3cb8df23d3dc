"""Message types exchanged over Zenoh and stored in flight logs (msgpack payloads).

Every message is a small frozen dataclass with a class-level ``KIND`` and ``SCHEMA_VERSION``, a
GPS-time stamp ``t_ns`` (integer ns; :class:`ControlCommandRaw` and :class:`TimeSync` also carry
autopilot time ``t_ap_ns``) and a ``source`` id. Encoding is explicit (see :func:`encode`):

- a msgpack map ``{"k": KIND, "v": SCHEMA_VERSION, <field>: <value>, ...}``;
- vectors (``tuple[float, ...]``) are msgpack arrays of floats;
- matrices (``Matrix``, numpy float64 2-D) are msgpack extension type 10: payload is two
  little-endian uint32 (rows, cols) followed by rows*cols little-endian float64 in row-major order.

:func:`decode` rejects unknown kinds, unknown schema versions, missing or mistyped fields and
non-finite numbers with :class:`MessageError` (whose text names the kind and the field); callers
count and log it, they never crash.
"""

from __future__ import annotations

import dataclasses
import math
import struct
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar

import msgpack
import numpy as np
import numpy.typing as npt

Matrix = npt.NDArray[np.float64]
MATRIX_EXT_TYPE = 10
Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]


class MessageError(ValueError):
    """A payload that cannot be decoded into a valid message."""


@dataclass(frozen=True)
class Message:
    """Base class: GPS time stamp and source id."""

    KIND: ClassVar[str] = ""
    SCHEMA_VERSION: ClassVar[int] = 1
    FINITE: ClassVar[bool] = True  # reject NaN/inf in numeric fields

    t_ns: int
    source: str


@dataclass(frozen=True)
class ImuSample(Message):
    """Specific force f_b [m/s^2] and angular rate omega_b [rad/s] at the IMU, averaged over
    ``dt_s`` seconds ending at ``t_ns``."""

    KIND: ClassVar[str] = "imu"
    f_b: Vec3
    omega_b: Vec3
    dt_s: float


@dataclass(frozen=True)
class GnssPos(Message):
    """Antenna position [lat rad, lon rad, h m] with 1-sigma NED [m]."""

    KIND: ClassVar[str] = "gnss_pos"
    lla: Vec3
    sigma_ned: Vec3


@dataclass(frozen=True)
class GnssVel(Message):
    """Antenna velocity v_n [m/s] with 1-sigma [m/s]."""

    KIND: ClassVar[str] = "gnss_vel"
    v_n: Vec3
    sigma_n: Vec3


@dataclass(frozen=True)
class Baro(Message):
    """Barometric height [m] (ellipsoidal height plus a slowly varying offset), 1-sigma [m]."""

    KIND: ClassVar[str] = "baro"
    h_m: float
    sigma_m: float


@dataclass(frozen=True)
class Airspeed(Message):
    """Pitot true airspeed along body x [m/s], 1-sigma [m/s]."""

    KIND: ClassVar[str] = "airspeed"
    tas_mps: float
    sigma_mps: float


@dataclass(frozen=True)
class Rpm(Message):
    """Propeller speed [rev/min], 1-sigma [rev/min]."""

    KIND: ClassVar[str] = "rpm"
    rpm: float
    sigma_rpm: float


@dataclass(frozen=True)
class ControlCommandRaw(Message):
    """Autopilot actuator commands (normalised, see conventions) stamped in autopilot time.

    ``t_ns`` is 0 (unknown GPS time); ``t_ap_ns`` is the autopilot clock."""

    KIND: ClassVar[str] = "cc_raw"
    t_ap_ns: int
    u: tuple[float, ...]


@dataclass(frozen=True)
class ControlCommand(Message):
    """Actuator commands re-tagged in GPS time by the time-sync service."""

    KIND: ClassVar[str] = "cc"
    u: tuple[float, ...]


@dataclass(frozen=True)
class TimeSync(Message):
    """One clock-pair sample: autopilot time ``t_ap_ns`` observed at GPS time ``t_ns``
    (as PX4's SYSTEM_TIME / TIMESYNC give)."""

    KIND: ClassVar[str] = "time_sync"
    t_ap_ns: int


@dataclass(frozen=True)
class Reference(Message):
    """Truth / reference trajectory sample (simulator truth or an external reference)."""

    KIND: ClassVar[str] = "reference"
    lla: Vec3
    v_n: Vec3
    q_nb: Vec4
    omega_b: Vec3
    wind_n: Vec3
    actuators: tuple[float, ...]


@dataclass(frozen=True)
class NavSolution(Message):
    """A navigation solution (GiiNav, VDM): state estimate and 1-sigma of its main blocks."""

    KIND: ClassVar[str] = "nav"
    lla: Vec3
    v_n: Vec3
    q_nb: Vec4
    sigma_pos_ned: Vec3
    sigma_vel_n: Vec3
    sigma_att: Vec3
    wind_n: Vec3
    n_state: int
    mode: str
    #: integrity of the VDM (bits of ``vdm_estimator.core.health.FLAGS``; 0 healthy), whether it
    #: is coasting (no GNSS accepted recently) and how many health resets it has had
    health: int = 0
    coasting: bool = False
    health_resets: int = 0
    #: body rate omega_ib^b [rad/s] (the VDM's angular-velocity state; GiiNav's last gyro
    #: sample minus its gyro bias); zeros when the producer does not know it
    omega_b: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class GnssOutageCommand(Message):
    """Withhold GNSS from navigation (``active``) for ``duration_s`` flight seconds (0 = until
    cleared), from flight (GPS) time ``start_t_ns`` [ns] on (0 = from the command's arrival), so
    a scripted outage starts at the same flight time however late the put is delivered."""

    KIND: ClassVar[str] = "gnss_outage"
    active: bool
    duration_s: float
    start_t_ns: int = 0


@dataclass(frozen=True)
class ReduceStateCommand(Message):
    """Switch the VDM filter to its reduced state layout now (``cmd/reduce_state``)."""

    KIND: ClassVar[str] = "reduce_state"


@dataclass(frozen=True)
class CommandAck(Message):
    """A service's answer to one command, on ``ack/<service>`` (:mod:`shared.commands`):
    ``accepted``, or rejected with ``reason``. ``command`` is the command's key suffix
    (e.g. ``cmd/gnss_outage``), ``command_t_ns`` / ``command_source`` its stamp and source
    (0 / empty when the payload could not be decoded)."""

    KIND: ClassVar[str] = "cmd_ack"
    command: str
    command_t_ns: int
    command_source: str
    accepted: bool
    reason: str


@dataclass(frozen=True)
class Status(Message):
    """A service's once-a-second status: integer counters and free-form float metrics."""

    KIND: ClassVar[str] = "status"
    FINITE: ClassVar[bool] = False
    counters: dict[str, int] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class MatrixMessage(Message):
    """A named matrix (e.g. a covariance) with its GPS stamp."""

    KIND: ClassVar[str] = "matrix"
    name: str
    value: Matrix = field(compare=False)


@dataclass(frozen=True)
class VdmInit(Message):
    """GiiNav's state handed to the VDM filter at ``t_ns`` (the last IMU stamp it processed).

    ``lla`` CoM [rad, rad, m], ``v_n`` [m/s] NED, ``q_nb`` scalar-first body FRD -> NED,
    ``bias_f`` [m/s^2], ``bias_w`` [rad/s], ``covariance`` (15, 15) of
    ``[dp_NED m, dv_n, dtheta_b rad, db_f, db_w]``; ``wind_n`` [m/s] (empty or 3) and
    ``wind_cov`` (0x0 or 3x3) when GiiNav estimates wind; ``omega_b`` (empty or 3) the last
    bias-corrected gyro sample [rad/s]. Published on ``keys.NAV_GIINAV_INIT``.
    """

    KIND: ClassVar[str] = "vdm_init"
    lla: Vec3
    v_n: Vec3
    q_nb: Vec4
    bias_f: Vec3
    bias_w: Vec3
    covariance: Matrix = field(compare=False)
    wind_n: tuple[float, ...]
    wind_cov: Matrix = field(compare=False)
    omega_b: tuple[float, ...]


MESSAGE_TYPES: dict[str, type[Message]] = {
    cls.KIND: cls
    for cls in (
        ImuSample,
        GnssPos,
        GnssVel,
        Baro,
        Airspeed,
        Rpm,
        ControlCommandRaw,
        ControlCommand,
        TimeSync,
        Reference,
        NavSolution,
        GnssOutageCommand,
        ReduceStateCommand,
        CommandAck,
        Status,
        MatrixMessage,
        VdmInit,
    )
}


def _pack_matrix(m: Matrix) -> msgpack.ExtType:
    a = np.ascontiguousarray(m, dtype="<f8")
    if a.ndim != 2:
        raise MessageError(f"matrix must be 2-D, got shape {a.shape}")
    return msgpack.ExtType(MATRIX_EXT_TYPE, struct.pack("<II", *a.shape) + a.tobytes())


def _unpack_ext(code: int, data: bytes) -> Any:
    if code != MATRIX_EXT_TYPE or len(data) < 8:
        raise MessageError(f"unknown msgpack extension type {code}")
    rows, cols = struct.unpack("<II", data[:8])
    if len(data) != 8 + 8 * rows * cols:
        raise MessageError(f"matrix extension of {rows}x{cols} has {len(data) - 8} data bytes")
    return np.frombuffer(data[8:], dtype="<f8").reshape(rows, cols).astype(np.float64)


def _to_wire(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return _pack_matrix(value) if value.ndim == 2 else [float(v) for v in value]
    if isinstance(value, tuple):
        return [float(v) for v in value]
    return value


def encode(msg: Message) -> bytes:
    """Encode a message as msgpack bytes (see module docstring for the layout).

    Raises :class:`MessageError` for a non-finite number in a message whose kind requires
    finite values (what :func:`decode` would refuse is never sent)."""
    body: dict[str, Any] = {"k": msg.KIND, "v": msg.SCHEMA_VERSION}
    for f in dataclasses.fields(msg):
        body[f.name] = _to_wire(getattr(msg, f.name))
    if msg.FINITE:
        check_finite(msg)
    return bytes(msgpack.packb(body, use_bin_type=True))


def check_finite(msg: Message) -> None:
    """Raise :class:`MessageError` naming the first non-finite numeric field of ``msg``."""
    for f in dataclasses.fields(msg):
        v = getattr(msg, f.name)
        if isinstance(v, float):
            ok = math.isfinite(v)
        elif isinstance(v, tuple | np.ndarray):
            ok = bool(np.all(np.isfinite(np.asarray(v, dtype=np.float64))))
        else:
            continue
        if not ok:
            raise MessageError(f"{msg.KIND}.{f.name}: non-finite value, not encoded")


_HINTS: dict[type[Message], dict[str, Any]] = {}


def _hints(cls: type[Message]) -> dict[str, Any]:
    """Resolved field annotations of a message class (cached)."""
    h = _HINTS.get(cls)
    if h is None:
        h = _HINTS[cls] = typing.get_type_hints(cls)
    return h


def _check_float(kind: str, name: str, v: Any, finite: bool) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MessageError(f"{kind}.{name}: expected a number, got {type(v).__name__}")
    x = float(v)
    if finite and not math.isfinite(x):
        raise MessageError(f"{kind}.{name}: non-finite value {x}")
    return x


def _convert(kind: str, name: str, tp: Any, v: Any, finite: bool) -> Any:
    origin = typing.get_origin(tp)
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise MessageError(f"{kind}.{name}: expected an integer, got {type(v).__name__}")
        return v
    if tp is float:
        return _check_float(kind, name, v, finite)
    if tp is str or tp is bool:
        if not isinstance(v, tp):
            raise MessageError(f"{kind}.{name}: expected {tp.__name__}, got {type(v).__name__}")
        return v
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(v, list | tuple):
            raise MessageError(f"{kind}.{name}: expected an array, got {type(v).__name__}")
        if not (len(args) == 2 and args[1] is Ellipsis) and len(v) != len(args):
            raise MessageError(f"{kind}.{name}: expected {len(args)} elements, got {len(v)}")
        return tuple(_check_float(kind, f"{name}[{i}]", x, finite) for i, x in enumerate(v))
    if origin is dict:
        if not isinstance(v, dict) or not all(isinstance(k, str) for k in v):
            raise MessageError(f"{kind}.{name}: expected a map with string keys")
        vt = typing.get_args(tp)[1]
        return {k: _convert(kind, f"{name}.{k}", vt, x, finite) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        if finite and not np.all(np.isfinite(v)):
            raise MessageError(f"{kind}.{name}: non-finite matrix entries")
        return v
    raise MessageError(f"{kind}.{name}: unsupported value {type(v).__name__}")


def decode(payload: bytes) -> Message:
    """Decode msgpack bytes into the message type named by its ``k`` field.

    Raises :class:`MessageError` naming the kind and field on any problem."""
    try:
        body = msgpack.unpackb(payload, raw=False, ext_hook=_unpack_ext, strict_map_key=True)
    except MessageError:
        raise
    except Exception as exc:  # msgpack raises several unrelated exception types
        raise MessageError(f"malformed msgpack payload ({len(payload)} bytes): {exc}") from exc
    if not isinstance(body, dict):
        raise MessageError(f"payload is a {type(body).__name__}, expected a map")
    kind = body.get("k")
    cls = MESSAGE_TYPES.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise MessageError(f"unknown message kind {kind!r}")
    if body.get("v") != cls.SCHEMA_VERSION:
        raise MessageError(
            f"{kind}: unsupported schema version {body.get('v')!r} "
            f"(this build reads {cls.SCHEMA_VERSION})"
        )
    hints = _hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name not in body:
            if f.default is not dataclasses.MISSING:  # a field added later, with its default
                continue
            raise MessageError(f"{kind}: missing field {f.name!r}")
        kwargs[f.name] = _convert(cls.KIND, f.name, hints[f.name], body[f.name], cls.FINITE)
    return cls(**kwargs)


def decode_as(payload: bytes, cls: type[Message]) -> Message:
    """Decode and require a given message type."""
    msg = decode(payload)
    if not isinstance(msg, cls):
        raise MessageError(f"expected {cls.KIND}, got {msg.KIND}")
    return msg
