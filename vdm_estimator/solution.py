"""The solution file written by ``vdmnav navigate`` and read by ``vdmnav evaluate``.

A NumPy ``.npz`` archive (see ``docs/solution-format.md``):

- ``meta``: a JSON string: ``{"flight": str, "scenario": str, "platform": str, "t0_ns": int,
  "outages": [[start_s, duration_s], ...], "methods": [names], ...}``;
- per method ``M`` (``vdm``, ``vdm_full``, ``giinav``, ``ins``, ``dead_reckoning``), arrays named
  ``M/<field>``: ``t_ns`` (N,) int64 GPS time, ``lla`` (N, 3), and optionally ``v_n`` (N, 3),
  ``q_nb`` (N, 4), ``sigma`` (N, k) square roots of the covariance diagonal, ``n_state`` (N,),
  ``step_ms`` (N,) processing time of the step that produced the sample, ``wind_n`` (N, 3),
  ``wind_sigma`` (N, 3), ``coef`` (N, n_c), ``coef_sigma`` (N, n_c); ``coef_names`` is stored in
  ``meta["coef_names"]``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

METHODS = ("vdm", "vdm_full", "giinav", "ins", "dead_reckoning")
REQUIRED_FIELDS = ("t_ns", "lla")


class SolutionError(ValueError):
    """An unreadable or inconsistent solution file."""


@dataclass
class Solution:
    """Solutions of several methods over one flight."""

    meta: dict[str, Any]
    methods: dict[str, dict[str, npt.NDArray[Any]]] = field(default_factory=dict)

    def add(self, method: str, **arrays: npt.NDArray[Any]) -> None:
        for f in REQUIRED_FIELDS:
            if f not in arrays:
                raise SolutionError(f"method {method!r}: missing {f!r}")
        n = len(arrays["t_ns"])
        for name, a in arrays.items():
            if len(a) != n:
                raise SolutionError(f"{method}/{name}: {len(a)} rows, expected {n}")
        self.methods[method] = {k: np.asarray(v) for k, v in arrays.items()}

    def save(self, path: str | Path) -> None:
        meta = dict(self.meta)
        meta["methods"] = sorted(self.methods)
        flat: dict[str, Any] = {"meta": np.array(json.dumps(meta))}
        for m, arrays in self.methods.items():
            for k, v in arrays.items():
                flat[f"{m}/{k}"] = v
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as fh:
            np.savez_compressed(fh, **flat)


def load_solution(path: str | Path) -> Solution:
    """Read a solution file; :class:`SolutionError` names the file and the problem."""
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise SolutionError(f"{path}: cannot read solution file: {exc}") from exc
    if "meta" not in data:
        raise SolutionError(f"{path}: no 'meta' entry")
    try:
        meta = json.loads(str(data.pop("meta")))
    except json.JSONDecodeError as exc:
        raise SolutionError(f"{path}: 'meta' is not JSON: {exc}") from exc
    sol = Solution(meta)
    grouped: dict[str, dict[str, npt.NDArray[Any]]] = {}
    for k, v in data.items():
        m, _, f = k.partition("/")
        grouped.setdefault(m, {})[f] = v
    for m, arrays in grouped.items():
        try:
            sol.add(m, **arrays)
        except SolutionError as exc:
            raise SolutionError(f"{path}: {exc}") from exc
    return sol
