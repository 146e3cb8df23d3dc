"""``vdmnav export FLIGHT --format mcap-json|csv -o OUT``: a flight log in viewer-readable form.

The flight log's msgpack payloads (``docs/log-format.md``) are opaque to Foxglove and
PlotJuggler. ``mcap-json`` rewrites the same channels (topic = the full key, log and publish
times kept) with JSON messages and the JSON Schema of each message kind (matrices become
arrays of rows); ``csv`` writes a folder with one table per stream (``<suffix>.csv``, ``/`` ->
``_``): ``log_time_ns`` then every field, vectors one column per element (``f_b.0``...), maps and
matrices as JSON text. The flight metadata goes along (MCAP metadata ``vdmnav.flight``, or
``flight.json`` in the folder).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from shared import flightlog_codec as codec
from shared import keys
from shared.flightlog import FlightLog, FlightLogError, read_flight
from shared.flightlog_info import METADATA_NAME, info_to_metadata
from shared.messages import Message
from vdm_estimator.solution import SolutionError
from vdm_estimator.solution_io.json_mcap import JsonMcapWriter, dumps

FORMATS = ("mcap-json", "csv")


def json_schema(cls: type[Message]) -> dict[str, Any]:
    """The flight log's schema of ``cls`` with matrices as arrays of number rows."""
    s = codec.json_schema(cls)
    for spec in codec.field_specs(cls):
        if spec.category == codec.F_MATRIX:
            s["properties"][spec.name] = {
                "type": "array",
                "items": {"type": "array", "items": {"type": ["number", "null"]}},
                "description": "matrix, list of rows",
            }
        elif spec.category in (codec.F_VEC, codec.F_VAR, codec.F_FLOAT, codec.F_MAP_FLOAT):
            s["properties"][spec.name] = _nullable(s["properties"][spec.name])
    return s


def _nullable(p: dict[str, Any]) -> dict[str, Any]:
    """Allow ``null`` (NaN in the log) where a number is expected."""
    out = dict(p)
    if out.get("type") == "number":
        out["type"] = ["number", "null"]
    for k in ("items", "additionalProperties"):
        if k in out:
            out[k] = _nullable(out[k])
    return out


def as_json(msg: Message) -> dict[str, Any]:
    """The message as a JSON-ready map (``k``, ``v`` and every field)."""
    body: dict[str, Any] = {"k": msg.KIND, "v": msg.SCHEMA_VERSION}
    for f in dataclasses.fields(msg):
        v = getattr(msg, f.name)
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, tuple):
            v = [float(x) for x in v]
        body[f.name] = v
    return body


def export_mcap_json(log: FlightLog, out: Path) -> int:
    """Write ``log`` as JSON MCAP at ``out``; returns the number of messages."""
    n = 0
    with JsonMcapWriter(out) as w:
        w.metadata(METADATA_NAME, info_to_metadata(log.info, log.vehicle))
        chans: dict[tuple[str, str], int] = {}
        for suffix, t_log, msg in log.messages():
            ck = (suffix, msg.KIND)
            cid = chans.get(ck)
            if cid is None:
                topic = keys.key(suffix, log.vehicle)
                cid = chans[ck] = w.channel(topic, json_schema(type(msg)), {"kind": msg.KIND})
            w.write(cid, t_log, dumps(as_json(msg)), publish_time_ns=max(msg.t_ns, 0))
            n += 1
    return n


def _flat(msg: Message) -> tuple[list[str], list[Any]]:
    names: list[str] = []
    cells: list[Any] = []
    for f in dataclasses.fields(msg):
        v = getattr(msg, f.name)
        if isinstance(v, tuple):
            names += [f"{f.name}.{i}" for i in range(len(v))]
            cells += [repr(float(x)) for x in v]
        elif isinstance(v, np.ndarray | dict):
            names.append(f.name)
            cells.append(json.dumps(v.tolist() if isinstance(v, np.ndarray) else v))
        else:
            names.append(f.name)
            cells.append(repr(v) if isinstance(v, float) else v)
    return names, cells


def export_csv(log: FlightLog, out: Path) -> int:
    """Write one CSV per stream into the folder ``out``; returns the number of messages."""
    out.mkdir(parents=True, exist_ok=True)
    meta = info_to_metadata(log.info, log.vehicle)
    (out / "flight.json").write_text(json.dumps(meta, indent=1) + "\n")
    n = 0
    for suffix in log.suffixes():
        rows = [
            (t, *_flat(m)) for t, m in zip(log.log_times(suffix), log.stream(suffix), strict=True)
        ]
        header = max((r[1] for r in rows), key=len)  # variable-length vectors: the longest
        with (out / f"{suffix.replace('/', '_')}.csv").open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["log_time_ns", *header])
            for t, _, cells in rows:
                w.writerow([int(t), *cells])
        n += len(rows)
    return n


def add_parser(subparsers: Any) -> None:
    """Register ``vdmnav export``."""
    p = subparsers.add_parser("export", help="write a flight log as JSON MCAP or CSV for viewers")
    p.add_argument("flight", type=Path, help="flight log (.mcap)")
    p.add_argument("--format", choices=FORMATS, default="mcap-json")
    p.add_argument(
        "-o", "--output", type=Path, required=True, help="file (mcap-json) or folder (csv)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``vdmnav export``."""
    try:
        log = read_flight(args.flight)
        for problem in log.errors[:5]:
            print(f"warning: {problem}")
        if args.format == "csv":
            n = export_csv(log, args.output)
        else:
            n = export_mcap_json(log, args.output)
    except (FlightLogError, SolutionError, OSError) as exc:
        print(f"error: {exc}")
        return 1
    print(f"export: {n} messages of {len(log.suffixes())} streams -> {args.output} ({args.format})")
    return 0
