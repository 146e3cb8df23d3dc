"""``vdmnav report``: run the standard scenarios end to end and write ``docs/results.md``.

Each case simulates a flight (``vdmnav simulate``), navigates it with every method
(``vdmnav navigate``) and evaluates the outages (``vdmnav evaluate``), through the same commands a
user runs; flights are cached in the work folder, so re-running only re-navigates.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vdm_estimator.evaluation.report import METHOD_LABELS


@dataclass(frozen=True)
class Case:
    """One report case: a scenario with simulator and navigator options."""

    label: str
    scenario: str
    sim_args: tuple[str, ...] = ()
    nav_args: tuple[str, ...] = ()
    config: str = "tp2"
    group: str = "paper-like flights"
    notes: str = ""
    tags: dict[str, str] = field(default_factory=dict)


def _cli(argv: list[str]) -> int:
    from vdm_estimator.cli import main

    return main(argv)


def run_case(case: Case, work: Path, seed: int, duration: float | None) -> dict[str, Any]:
    """Simulate (cached), navigate and evaluate one case; returns the evaluation object."""
    slug = case.label.replace(" ", "_").replace("/", "-").replace("%", "pc")
    flight = work / "flights" / f"{slug}.mcap"
    sol = work / "solutions" / f"{slug}.npz"
    res = work / "results" / f"{slug}.json"
    plots = work / "plots" / slug
    if not flight.exists():
        flight.parent.mkdir(parents=True, exist_ok=True)
        argv = ["simulate", "--scenario", case.scenario, "--seed", str(seed), "-o", str(flight)]
        if duration:
            argv += ["--duration", str(duration)]
        if _cli(argv + list(case.sim_args)) != 0:
            raise RuntimeError(f"simulate failed for {case.label}")
    t = time.perf_counter()
    if _cli(["navigate", str(flight), "--config", case.config, "-o", str(sol), *case.nav_args]):
        raise RuntimeError(f"navigate failed for {case.label}")
    nav_s = time.perf_counter() - t
    argv = ["evaluate", str(sol), "--reference", str(flight), "--json", str(res)]
    if _cli(argv + ["--plots", str(plots)]) != 0:
        raise RuntimeError(f"evaluate failed for {case.label}")
    out: dict[str, Any] = json.loads(res.read_text())
    out["navigate_s"] = nav_s
    out["plots"] = str(plots)
    return out


def _row(case: Case, o: dict[str, Any]) -> str:
    methods = o["methods"]
    cells = []
    for name in ("vdm", "vdm_full", "vdm_airspeed", "ins", "dead_reckoning", "wind_floor"):
        m = methods.get(name)
        cells.append("-" if m is None else f"{m['rms_h_m']:.0f} / {m['max_h_m']:.0f}")
    head = f"| {case.label} | {o['start_s'] / 60:.0f}+{o['duration_s'] / 60:.0f} min |"
    return head + " | ".join(cells) + " |"


def results_markdown(results: list[tuple[Case, dict[str, Any]]], command: str) -> str:
    """The ``docs/results.md`` text: one table per group, cells ``RMS / max`` horizontal [m]."""
    cols = ("vdm", "vdm_full", "vdm_airspeed", "ins", "dead_reckoning", "wind_floor")
    lines = [
        "# Results",
        "",
        f"Produced by `{command}`. Cells are horizontal error RMS / max [m] over each GNSS",
        "outage, against the simulator's truth. The wind floor is the oracle that knows the true",
        "air-relative velocity and holds the best constant wind (`vdm_estimator/evaluation/floor.py`).",
        "",
    ]
    groups: dict[str, list[tuple[Case, dict[str, Any]]]] = {}
    for case, res in results:
        groups.setdefault(case.group, []).append((case, res))
    for group, items in groups.items():
        lines += [f"## {group}", ""]
        lines.append("| case | outage | " + " | ".join(METHOD_LABELS[c] for c in cols) + " |")
        lines.append("|---|---|" + "---:|" * len(cols))
        for case, res in items:
            for o in res["outages"]:
                lines.append(_row(case, o))
        lines.append("")
        for case, res in items:
            if case.notes:
                lines.append(f"- {case.label}: {case.notes}")
        lines.append("")
    return "\n".join(lines)
