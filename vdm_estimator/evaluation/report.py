"""Evaluate solutions over every outage of a flight: the JSON object and the markdown table.

JSON (fixed interface, issue "Evaluation and reports"):
``{"flight": .., "outages": [{"start_s": .., "duration_s": .., "methods": {"vdm": {"rms_h_m": ..,
"max_h_m": .., "end_h_m": .., "rms_v_m": .., "reconverge_s": ..}, "ins": {..},
"dead_reckoning": {..}, "wind_floor": {..}}}]}``; plus ``"wind_hold"`` (the held-wind oracle,
``evaluation/floor.py``) when the reference covers the minute before the outage. With
``reference_info`` (``evaluation/reference.py``: ``{"kind": "truth"|"gnss", "stream": ..,
"description": ..}``) the object carries it as ``"reference"``; against GNSS fixes the rows that
need truth are left out and listed with their reason in ``"omitted"`` (``{"wind_floor": reason,
"wind_hold": reason, "nees_vel_h": reason}``), never reported as numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from vdm_estimator.evaluation.floor import wind_floor_trajectory, wind_hold_trajectory
from vdm_estimator.evaluation.metrics import NS, outage_metrics
from vdm_estimator.evaluation.reference import NEEDS_TRUTH, NEES_VEL_REASON
from vdm_estimator.evaluation.trajectory import Trajectory

#: Display order and labels of the methods.
METHOD_LABELS: dict[str, str] = {
    "vdm": "VDM",
    "vdm_full": "VDM full state",
    "vdm_airspeed": "VDM + airspeed",
    "ins": "inertial coasting",
    "dead_reckoning": "wind-relative DR",
    "wind_floor": "wind floor",
    "wind_hold": "held-wind oracle",
}
NAV_METHODS = ("vdm", "vdm_full", "vdm_airspeed", "ins", "dead_reckoning")


def evaluate(
    flight: str,
    reference: Trajectory,
    solutions: Mapping[str, Trajectory],
    outages: Sequence[tuple[float, float]],
    t0_ns: int,
    reference_info: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Metrics for every outage and method present, plus the wind floor when truth allows.

    Raises ValueError naming the outage when the reference has no sample inside it."""
    truth = reference_info is None or reference_info.get("kind") == "truth"
    out: list[dict[str, Any]] = []
    for start_s, duration_s in outages:
        t_a = t0_ns + int(round(start_s * NS))
        t_b = t_a + int(round(duration_s * NS))
        if not np.any((reference.t_ns >= t_a) & (reference.t_ns < t_b)):
            where = reference_info.get("stream", "reference") if reference_info else "reference"
            raise ValueError(
                f"outage {start_s:g} s + {duration_s:g} s: no reference sample ({where}) inside it"
            )
        methods: dict[str, Any] = {}
        for name in list(NAV_METHODS) + sorted(set(solutions) - set(NAV_METHODS)):
            if name not in solutions or name == "giinav":
                continue
            methods[name] = outage_metrics(solutions[name], reference, t_a, t_b).as_dict()
        if truth and reference.wind_n is not None:
            floor = wind_floor_trajectory(reference, t_a, t_b)
            m = outage_metrics(floor, reference, t_a, t_b).as_dict()
            m["reconverge_s"] = None  # the oracle exists only during the outage
            methods["wind_floor"] = m
            hold = _held_wind(reference, t_a, t_b)
            if hold is not None:
                methods["wind_hold"] = hold
        out.append({"start_s": start_s, "duration_s": duration_s, "methods": methods})
    result: dict[str, Any] = {"flight": flight}
    if reference_info is not None:
        result["reference"] = dict(reference_info)
    result["outages"] = out
    if not truth:
        result["omitted"] = {**NEEDS_TRUTH, "nees_vel_h": NEES_VEL_REASON}
    return result


def _held_wind(reference: Trajectory, t_a: int, t_b: int) -> dict[str, Any] | None:
    """Metrics of the held-wind oracle; None when the reference does not cover the minute
    before the outage."""
    try:
        hold = wind_hold_trajectory(reference, t_a, t_b)
    except ValueError:
        return None
    m = outage_metrics(hold, reference, t_a, t_b).as_dict()
    m["reconverge_s"] = None
    return m


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.1f}"


def _fmt2(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.2f}"


def _recon(m: Mapping[str, Any]) -> str:
    return "diverged" if m.get("diverged") else _fmt(m["reconverge_s"])


def markdown_table(result: Mapping[str, Any]) -> str:
    """One row per outage and method: RMS / max / end horizontal, RMS vertical, reconvergence."""
    lines = [f"Flight `{result['flight']}`"]
    if "reference" in result:
        lines.append(f"reference: {result['reference']['description']}")
    lines += [
        "",
        "| outage | method | RMS h [m] | max h [m] | end h [m] | RMS v [m] | reconverge [s] "
        "| NEES pos h | NEES vel h |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for o in result["outages"]:
        label = f"{o['start_s'] / 60:.1f} min + {o['duration_s'] / 60:.1f} min"
        for name, m in o["methods"].items():
            lines.append(
                f"| {label} | {METHOD_LABELS.get(name, name)} | {_fmt(m['rms_h_m'])} | "
                f"{_fmt(m['max_h_m'])} | {_fmt(m['end_h_m'])} | {_fmt(m['rms_v_m'])} | "
                f"{_recon(m)} | {_fmt2(m.get('nees_pos_h'))} | {_fmt2(m.get('nees_vel_h'))} |"
            )
    lines += _omitted_lines(result.get("omitted", {}))
    return "\n".join(lines)


def _omitted_lines(omitted: Mapping[str, str]) -> list[str]:
    """One line per reason: the rows (and columns) left out for it."""
    by_reason: dict[str, list[str]] = {}
    for name, reason in omitted.items():
        label = "NEES vel h" if name == "nees_vel_h" else METHOD_LABELS.get(name, name)
        by_reason.setdefault(reason, []).append(label)
    if not by_reason:
        return []
    return ["", *(f"- left out: {', '.join(v)}: {r}; not in this log"
                  for r, v in by_reason.items())]  # fmt: skip
