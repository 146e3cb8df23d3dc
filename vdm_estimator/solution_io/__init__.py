"""Writing a :class:`~vdm_estimator.solution.Solution` in the format its file name asks for.

``.npz`` is the NumPy archive ``vdmnav evaluate`` reads (:mod:`vdm_estimator.solution`);
``.mcap`` is MCAP with JSON messages and JSON Schemas that Foxglove and PlotJuggler open
(:mod:`.mcap_json`); ``.csv`` is one comma-separated table plus a ``.meta.json`` sidecar
(:mod:`.csv_table`). ``docs/solution-format.md`` describes all three.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vdm_estimator.solution import Solution, SolutionError

SUFFIXES = (".npz", ".mcap", ".csv")


def solution_path(text: str) -> Path:
    """argparse ``type=`` for a solution output: rejects unknown suffixes before any work."""
    p = Path(text)
    if p.suffix.lower() not in SUFFIXES:
        raise argparse.ArgumentTypeError(
            f"{text}: unknown solution format {p.suffix or '(no suffix)'!r} "
            f"(use {', '.join(SUFFIXES)})"
        )
    return p


def write_solution(sol: Solution, path: str | Path) -> None:
    """Write ``sol`` to ``path`` as ``.npz``, ``.mcap`` or ``.csv`` (by suffix)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        sol.save(p)
    elif suffix == ".mcap":
        from vdm_estimator.solution_io.mcap_json import write_solution_mcap

        write_solution_mcap(sol, p)
    elif suffix == ".csv":
        from vdm_estimator.solution_io.csv_table import write_solution_csv

        write_solution_csv(sol, p)
    else:
        raise SolutionError(f"{p}: unknown solution format {suffix!r} (use {', '.join(SUFFIXES)})")
