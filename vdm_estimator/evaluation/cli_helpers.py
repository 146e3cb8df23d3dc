"""Conversions between solution files and trajectories."""

from __future__ import annotations

import numpy as np

from vdm_estimator.evaluation.trajectory import Trajectory
from vdm_estimator.solution import Solution


def solution_trajectories(sol: Solution) -> dict[str, Trajectory]:
    """One :class:`Trajectory` per method of a solution (duplicate time stamps dropped)."""
    out = {}
    for m, arr in sol.methods.items():
        t = np.asarray(arr["t_ns"], dtype=np.int64)
        keep = np.concatenate([[True], np.diff(t) > 0]) if len(t) else np.zeros(0, bool)
        out[m] = Trajectory(m, t[keep], np.asarray(arr["lla"], dtype=float)[keep])
    return out
