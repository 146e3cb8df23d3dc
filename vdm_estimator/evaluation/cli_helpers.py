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
        sig = arr.get("sigma")
        sp = sv = None
        if sig is not None and np.ndim(sig) == 2 and np.shape(sig)[0] == len(t):
            sig = np.asarray(sig, dtype=float)[keep]
            sp = sig[:, 0:3] if sig.shape[1] >= 3 else None
            sv = sig[:, 3:6] if sig.shape[1] >= 6 else None
        v = arr.get("v_n")
        v_n = np.asarray(v, dtype=float)[keep] if v is not None and len(v) == len(t) else None
        out[m] = Trajectory(m, t[keep], np.asarray(arr["lla"], dtype=float)[keep], v_n,
                            sigma_pos=sp, sigma_vel=sv)  # fmt: skip
    return out
