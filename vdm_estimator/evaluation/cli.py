"""``vdmnav evaluate SOLUTION --reference FLIGHT [--json FILE] [--plots DIR]``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from shared import keys
from shared.flightlog import FlightLogError, read_flight
from vdm_estimator.evaluation.cli_helpers import solution_trajectories
from vdm_estimator.evaluation.report import evaluate, markdown_table
from vdm_estimator.evaluation.trajectory import Trajectory
from vdm_estimator.solution import SolutionError, load_solution


def reference_from_flight(
    path: str | Path,
) -> tuple[Trajectory, tuple[tuple[float, float], ...], int]:
    """Truth trajectory, outages and t0 of a flight log."""
    log = read_flight(path)
    if keys.REFERENCE_TRUTH not in log.suffixes():
        raise FlightLogError(
            f"{path}: no reference ({keys.REFERENCE_TRUTH}) stream to evaluate against"
        )
    a = log.arrays(keys.REFERENCE_TRUTH)
    t = np.asarray(a["t_ns"], dtype=np.int64)
    order = np.argsort(t, kind="stable")
    keep = order[np.concatenate([[True], np.diff(t[order]) > 0])]
    ref = Trajectory(
        "reference",
        t[keep],
        np.asarray(a["lla"], dtype=float)[keep],
        np.asarray(a["v_n"], dtype=float)[keep],
        np.asarray(a["wind_n"], dtype=float)[keep],
    )
    return ref, tuple(log.info.outages), log.info.t0_ns


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("evaluate", help="outage metrics of a solution against a reference flight")
    p.add_argument("solution", help="solution file written by `vdmnav navigate`")
    p.add_argument("--reference", required=True, help="flight log carrying the reference")
    p.add_argument("--json", dest="json_path", help="write the result object to this file")
    p.add_argument("--plots", help="write PNG plots into this folder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        sol = load_solution(args.solution)
        ref, outages, t0_ns = reference_from_flight(args.reference)
    except (SolutionError, FlightLogError) as exc:
        print(f"error: {exc}")
        return 1
    outages = tuple(tuple(o) for o in sol.meta.get("outages", outages))  # type: ignore[misc]
    if not outages:
        print("error: the flight and the solution carry no outage to evaluate")
        return 1
    result = evaluate(str(args.reference), ref, solution_trajectories(sol), outages, t0_ns)
    print(markdown_table(result))
    if args.json_path:
        Path(args.json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json_path).write_text(json.dumps(result, indent=2))
        print(f"wrote {args.json_path}")
    if args.plots:
        from vdm_estimator.evaluation.plots import write_plots

        for f in write_plots(sol, ref, outages, t0_ns, Path(args.plots)):
            print(f"wrote {f}")
    return 0
