"""``vdmnav demo``: the main job on its built-in default.

Simulates a standard flight (``rtf15``: TP2, 16 min, an 8-minute GNSS outage after 6 min),
navigates it with the VDM filter, inertial coasting and wind-relative dead reckoning, and prints
the outage table beside the wind floor, with the plots it wrote. ``--graph`` runs the same flight
through the Zenoh service graph instead of the offline runner (when the graph is available).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("demo", help="run the built-in demonstration (simulate, navigate, evaluate)")
    p.add_argument("--out", default="out/demo", help="output folder")
    p.add_argument(
        "--scenario", default="rtf15", help="simulator scenario (vdmnav simulate --list)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=None, help="shorten the flight (s)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from vdm_estimator.cli import main
    from vdm_estimator.sim.scenarios import get_scenario

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    flight, sol = out / f"{args.scenario}.mcap", out / f"{args.scenario}.npz"
    config = get_scenario(args.scenario).platform
    sim = ["simulate", "--scenario", args.scenario, "--seed", str(args.seed), "-o", str(flight)]
    if args.duration:
        sim += ["--duration", str(args.duration)]
    steps = [
        sim,
        ["navigate", str(flight), "--config", config, "-o", str(sol)],
        ["evaluate", str(sol), "--reference", str(flight), "--json", str(out / "evaluation.json"),
         "--plots", str(out / "plots")],
    ]  # fmt: skip
    for argv in steps:
        print(f"$ vdmnav {' '.join(argv)}", flush=True)
        rc = main(argv)
        if rc != 0:
            return rc
    print(f"demo: flight {flight}, solution {sol}, plots in {out / 'plots'}")
    return 0
