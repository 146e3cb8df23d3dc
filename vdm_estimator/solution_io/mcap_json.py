"""A solution as MCAP with JSON messages (``vdmnav navigate -o SOLUTION.mcap``).

Per method ``M`` (``docs/solution-format.md``):

- ``/M/position``: ``foxglove.LocationFix`` (degrees, ellipsoidal height, ENU covariance from the
  position 1-sigma when ``sigma`` is present);
- ``/M/attitude``: ``foxglove.PoseInFrame`` in frame ``ned`` (position north, east, down [m] from
  the method's first epoch; orientation ``q_nb`` body FRD -> NED);
- ``/M/velocity`` (``v_n``), ``/M/wind`` (``wind_n``, ``wind_sigma``), ``/M/coefficients`` and
  ``/M/coefficient_sigma`` (one number per name of ``meta["coef_names"]``): plain JSON;
- every other array of the method (``sigma``, ``n_state``, ``step_ms``, and whatever a newer
  solution adds) on ``/M/<field>`` as ``{"timestamp", "value"}``.

Log time and ``timestamp`` are the epoch's GPS time [ns]. The solution's ``meta`` is the MCAP
metadata record ``vdmnav.solution`` (key ``json``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from vdm_estimator.solution import Solution
from vdm_estimator.solution_io import schemas as sc
from vdm_estimator.solution_io.json_mcap import JsonMcapWriter, dumps, stamp

Arrays = dict[str, npt.NDArray[Any]]
Rows = Iterator[dict[str, Any]]
METADATA_NAME = "vdmnav.solution"
EARTH_R = 6_378_137.0  # only for the local NED offsets of the pose panel (spherical, m)


def _position(a: Arrays) -> Rows:
    lla = np.asarray(a["lla"], float)
    lat, lon = np.degrees(lla[:, 0]).tolist(), np.degrees(lla[:, 1]).tolist()
    h = lla[:, 2].tolist()
    sig = a.get("sigma")
    var: list[list[float]] | None = None
    if sig is not None and sig.ndim == 2 and sig.shape[1] >= 3:
        s2 = np.asarray(sig[:, :3], float) ** 2
        ok = np.all(np.isfinite(s2), axis=1)
        s2 = np.where(ok[:, None], s2, 0.0)
        var = s2.tolist()
        kinds = np.where(ok, 2, 0).tolist()
    zero = [0.0] * 9
    for i in range(len(lat)):
        cov, kind = zero, 0
        if var is not None:
            n, e, d = var[i]
            cov, kind = [e, 0.0, 0.0, 0.0, n, 0.0, 0.0, 0.0, d], kinds[i]
        yield {
            "frame_id": "wgs84",
            "latitude": lat[i],
            "longitude": lon[i],
            "altitude": h[i],
            "position_covariance": cov,
            "position_covariance_type": kind,
        }


def _attitude(a: Arrays) -> Rows:
    lla = np.asarray(a["lla"], float)
    north = (lla[:, 0] - lla[0, 0]) * EARTH_R
    east = (lla[:, 1] - lla[0, 1]) * EARTH_R * np.cos(lla[0, 0])
    down = -(lla[:, 2] - lla[0, 2])
    pos = np.column_stack([north, east, down]).tolist()
    q = np.asarray(a["q_nb"], float).tolist()
    for p, (w, x, y, z) in zip(pos, q, strict=True):
        yield {
            "frame_id": "ned",
            "pose": {
                "position": {"x": p[0], "y": p[1], "z": p[2]},
                "orientation": {"x": x, "y": y, "z": z, "w": w},
            },
        }


def _named(values: npt.NDArray[Any], names: list[str]) -> Rows:
    for row in np.asarray(values, float).tolist():
        yield dict(zip(names, row, strict=True))


def _rows_of(values: npt.NDArray[Any], key: str) -> Rows:
    v = np.asarray(values)
    flat = v.reshape(len(v), -1) if v.ndim > 2 else v
    for x in flat.tolist():
        yield {key: x}


def _zip(*parts: Rows) -> Rows:
    for ds in zip(*parts, strict=True):
        out: dict[str, Any] = {}
        for d in ds:
            out.update(d)
        yield out


Channel = tuple[str, sc.Schema, Callable[[], Rows], bool]


def _channels(method: str, a: Arrays, coef_names: list[str]) -> list[Channel]:
    """(topic, schema, row generator, has free strings) for every array of one method.

    Channels whose only strings are fixed frame ids take the fast NaN -> null path."""
    used = {"t_ns", "lla"}
    out: list[Channel] = [(f"/{method}/position", sc.LOCATION_FIX, lambda: _position(a), False)]
    if "q_nb" in a:
        used.add("q_nb")
        out.append((f"/{method}/attitude", sc.POSE_IN_FRAME, lambda: _attitude(a), False))
    if "v_n" in a:
        used.add("v_n")
        schema = sc.plain("vdmnav.Velocity", "velocity NED [m/s]", {"v_n": sc.VEC3(3, "m/s NED")})
        out.append((f"/{method}/velocity", schema, lambda: _rows_of(a["v_n"], "v_n"), False))
    if "wind_n" in a:
        fields = {"wind_n": sc.VEC3(3, "wind velocity NED [m/s]")}
        parts = ["wind_n"]
        if "wind_sigma" in a:
            fields["wind_sigma"] = sc.VEC3(3, "1-sigma [m/s]")
            parts.append("wind_sigma")
        used.update(parts)
        schema = sc.plain("vdmnav.Wind", "wind estimate", fields)
        out.append(
            (
                f"/{method}/wind",
                schema,
                lambda: _zip(*(_rows_of(a[p], p) for p in parts)),
                False,
            )
        )
    for arr, topic, desc in (
        ("coef", "coefficients", "aerodynamic coefficient estimates"),
        ("coef_sigma", "coefficient_sigma", "1-sigma of the coefficients (null when frozen)"),
    ):
        if arr in a and a[arr].ndim == 2 and len(coef_names) == a[arr].shape[1]:
            used.add(arr)
            names = list(coef_names)
            schema = sc.plain(f"vdmnav.{topic}", desc, {n: sc.NUMBER for n in names})
            out.append((f"/{method}/{topic}", schema, partial(_named, a[arr], names), False))
    for name in sorted(set(a) - used):
        v = a[name]
        desc = f"solution array {method}/{name}"
        schema = sc.plain(
            f"vdmnav.{name}", desc, {"value": sc.value_schema(v.shape[1:], v.dtype.kind, desc)}
        )
        has_str = v.dtype.kind in "USO"
        out.append((f"/{method}/{name}", schema, partial(_rows_of, v, "value"), has_str))
    return out


def write_solution_mcap(sol: Solution, path: str | Path) -> None:
    """Write every method and array of ``sol`` to ``path`` (see the module docstring)."""
    import json

    meta = dict(sol.meta)
    meta["methods"] = sorted(sol.methods)
    coef_names = [str(n) for n in meta.get("coef_names", [])]
    with JsonMcapWriter(path, profile="") as w:
        w.metadata(METADATA_NAME, {"json": json.dumps(meta, default=str)})
        for method in sorted(sol.methods):
            a = sol.methods[method]
            t = np.asarray(a["t_ns"], np.int64).tolist()
            for topic, schema, rows, has_str in _channels(method, a, coef_names):
                cid = w.channel(topic, schema, {"method": method})
                for ti, row in zip(t, rows(), strict=True):
                    w.write(cid, ti, dumps({"timestamp": stamp(ti), **row}, has_strings=has_str))
