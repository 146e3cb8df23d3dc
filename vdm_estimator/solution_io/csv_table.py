"""A solution as one CSV table (``vdmnav navigate -o SOLUTION.csv``) plus ``SOLUTION.meta.json``.

One row per (method, epoch), methods one after the other, with a header row. Columns: ``method``,
``t_ns`` (GPS ns), ``t_s`` (s since the flight's ``t0_ns``), ``lat_deg``, ``lon_deg``, ``h_m``,
then every other array of the solution flattened to one column per element: ``v_n`` ->
``v_n, v_e, v_d``; ``q_nb`` -> ``q0..q3``; ``coef``/``coef_sigma`` -> ``coef.<name>`` /
``coef_sigma.<name>``; any other (N, k) array -> ``<name>.<i>``; (N,) -> ``<name>``. A method
without an array leaves its cells empty; NaN is written as ``nan``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from vdm_estimator.solution import Solution, SolutionError

FIXED = {"v_n": ["v_n", "v_e", "v_d"], "q_nb": ["q0", "q1", "q2", "q3"]}


def _columns(name: str, v: npt.NDArray[Any], coef_names: list[str]) -> list[str]:
    if v.ndim == 1:
        return [name]
    k = int(np.prod(v.shape[1:]))
    if name in FIXED and len(FIXED[name]) == k:
        return FIXED[name]
    if name in ("coef", "coef_sigma") and len(coef_names) == k:
        return [f"{name}.{c}" for c in coef_names]
    return [f"{name}.{i}" for i in range(k)]


def _cells(v: npt.NDArray[Any]) -> list[list[Any]]:
    flat = v.reshape(len(v), -1)
    if flat.dtype.kind == "f":
        return [[repr(x) for x in row] for row in flat.tolist()]
    return flat.tolist()  # type: ignore[no-any-return]


def write_solution_csv(sol: Solution, path: str | Path) -> None:
    """Write ``sol`` as a CSV table at ``path`` and its meta at ``path`` with ``.meta.json``."""
    p = Path(path)
    meta = dict(sol.meta)
    meta["methods"] = sorted(sol.methods)
    coef_names = [str(n) for n in meta.get("coef_names", [])]
    t0 = int(meta.get("t0_ns", 0))
    cols: dict[str, list[str]] = {}
    for a in sol.methods.values():
        for name in sorted(set(a) - {"t_ns", "lla"}):
            cols.setdefault(name, _columns(name, a[name], coef_names))
    header = ["method", "t_ns", "t_s", "lat_deg", "lon_deg", "h_m"]
    for names in cols.values():
        header += names
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with p.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for method in sorted(sol.methods):
                a = sol.methods[method]
                t = np.asarray(a["t_ns"], np.int64)
                lla = np.asarray(a["lla"], float)
                base = np.column_stack([np.degrees(lla[:, :2]), lla[:, 2]])
                blocks = [_cells(base)]
                for name, names in cols.items():
                    if name in a:
                        blocks.append(_cells(a[name]))
                    else:
                        blocks.append([[""] * len(names)] * len(t))
                ts = ((t - t0) * 1e-9).tolist()
                for i, ti in enumerate(t.tolist()):
                    row: list[Any] = [method, ti, repr(ts[i])]
                    for b in blocks:
                        row += b[i]
                    w.writerow(row)
        p.with_suffix(".meta.json").write_text(json.dumps(meta, indent=1, default=str) + "\n")
    except OSError as exc:
        raise SolutionError(f"{p}: cannot write: {exc.strerror}") from exc
