"""``vdmnav evaluate SOLUTION --reference FLIGHT [--against auto|truth|gnss] [--json FILE]
[--plots DIR]``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from shared.flightlog import FlightLogError
from vdm_estimator.evaluation.cli_helpers import solution_trajectories
from vdm_estimator.evaluation.reference import CHOICES, reference_from_flight
from vdm_estimator.evaluation.report import evaluate, markdown_table
from vdm_estimator.solution import SolutionError, load_solution

__all__ = ["add_parser", "reference_from_flight", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("evaluate", help="outage metrics of a solution against a reference flight")
    p.add_argument("solution", help="solution file written by `vdmnav navigate`")
    p.add_argument("--reference", required=True, help="flight log carrying the reference")
    p.add_argument(
        "--against",
        choices=CHOICES,
        default="auto",
        help="reference: the log's truth (reference/truth), its GNSS fixes (all of them, the "
        "held-back ones inside the outages), or auto: truth if the log has it, else GNSS",
    )
    p.add_argument("--json", dest="json_path", help="write the result object to this file")
    p.add_argument("--plots", help="write PNG plots into this folder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        sol = load_solution(args.solution)
        fref = reference_from_flight(args.reference, getattr(args, "against", "auto"))
    except (SolutionError, FlightLogError) as exc:
        print(f"error: {exc}")
        return 1
    ref, t0_ns = fref.trajectory, fref.t0_ns
    outages = tuple(tuple(o) for o in sol.meta.get("outages", fref.outages))  # type: ignore[misc]
    if not outages:
        print("error: the flight and the solution carry no outage to evaluate")
        return 1
    try:
        result = evaluate(str(args.reference), ref, solution_trajectories(sol), outages, t0_ns,
                          fref.as_dict())  # fmt: skip
    except ValueError as exc:
        print(f"error: {args.reference}: {exc}")
        return 1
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
