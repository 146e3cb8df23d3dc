"""``vdmnav demo``: the main job on its built-in default.

It runs what exists of the pipeline, end to end, on a simulated flight."""

from __future__ import annotations

import argparse

from vdm_estimator.config import load_platform_config


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("demo", help="run the built-in demonstration")
    p.add_argument("--out", default="out/demo", help="output folder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for name in ("tp2", "concordes"):
        cfg = load_platform_config(name)
        print(f"platform {cfg.name}: {cfg.kind}, {len(cfg.coefficients)} coefficients")
    return 0
