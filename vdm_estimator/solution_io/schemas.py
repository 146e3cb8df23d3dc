"""JSON Schemas of the solution's MCAP channels.

Positions and attitude use the layouts of Foxglove's well-known ``foxglove.LocationFix`` and
``foxglove.PoseInFrame`` messages (field names and meaning as Foxglove documents them), so the
Foxglove map and 3D panels and PlotJuggler decode them without plugins. Everything else is plain
JSON: an object with ``timestamp`` and named numbers or fixed-length number arrays.
"""

from __future__ import annotations

from typing import Any

Schema = dict[str, Any]

TIME: Schema = {
    "title": "time",
    "description": "GPS time of the epoch (seconds and nanoseconds since 1980-01-06)",
    "type": "object",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
    "required": ["sec", "nsec"],
}
NUMBER: Schema = {"type": ["number", "null"]}  # null stands for NaN / inf (JSON has neither)


def _vec(n: int, desc: str) -> Schema:
    return {
        "type": "array",
        "items": NUMBER,
        "minItems": n,
        "maxItems": n,
        "description": desc,
    }


def _xyz(names: str) -> Schema:
    return {
        "type": "object",
        "properties": {a: {"type": "number"} for a in names},
        "required": list(names),
    }


LOCATION_FIX: Schema = {
    "title": "foxglove.LocationFix",
    "description": "A navigation satellite fix for any Global Navigation Satellite System",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "frame_id": {"type": "string"},
        "latitude": {"type": "number", "description": "Latitude in degrees"},
        "longitude": {"type": "number", "description": "Longitude in degrees"},
        "altitude": {"type": "number", "description": "Altitude in meters (ellipsoidal)"},
        "position_covariance": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 9,
            "maxItems": 9,
            "description": "Position covariance (m^2), East-North-Up, row-major",
        },
        "position_covariance_type": {
            "type": "integer",
            "enum": [0, 1, 2, 3],
            "description": "0 unknown, 1 approximated, 2 diagonal known, 3 known",
        },
    },
    "required": [
        "timestamp",
        "frame_id",
        "latitude",
        "longitude",
        "altitude",
        "position_covariance",
        "position_covariance_type",
    ],
}

POSE_IN_FRAME: Schema = {
    "title": "foxglove.PoseInFrame",
    "description": "A timestamped pose for an object or reference frame in 3D space",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "frame_id": {"type": "string"},
        "pose": {
            "type": "object",
            "properties": {"position": _xyz("xyz"), "orientation": _xyz("xyzw")},
            "required": ["position", "orientation"],
        },
    },
    "required": ["timestamp", "frame_id", "pose"],
}


def plain(title: str, description: str, fields: dict[str, Schema]) -> Schema:
    """A plain-JSON channel schema: ``timestamp`` plus ``fields`` (all required)."""
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {"timestamp": TIME, **fields},
        "required": ["timestamp", *fields],
    }


def value_schema(shape: tuple[int, ...], kind: str, desc: str) -> Schema:
    """Schema of one row of an array of ``shape`` (without the row axis) and dtype ``kind``."""
    if kind in "US":
        return {"type": "string", "description": desc}
    if kind == "O":
        return {"description": desc}
    if kind == "b":
        return {"type": "boolean", "description": desc}
    if not shape:
        return {**NUMBER, "description": desc}
    n = 1
    for s in shape:
        n *= s
    return _vec(n, desc + (f" (row-major {shape})" if len(shape) > 1 else ""))


VEC3 = _vec  # fixed-length number array: VEC3(n, description)
