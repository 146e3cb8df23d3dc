"""Outage metrics of the paper's Table I and more (VDMNav Sec. V).

For each outage ``[t_start, t_end]`` and each method:

- ``rms_h_m``: RMS of the horizontal absolute trajectory error over the outage (Table I "RMS");
- ``max_h_m``: its maximum (Table I "Max");
- ``end_h_m``: the horizontal error at the end of the outage;
- ``rms_v_m``: RMS of the vertical error over the outage;
- ``reconverge_s``: time after GNSS returns until the horizontal error is back under twice its
  pre-outage level (RMS over the ``pre_window_s`` before the outage, at least ``min_level_m``);
  ``None`` when it never is within the data.

Errors are evaluated at the reference's time stamps, the method's positions interpolated linearly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vdm_estimator.evaluation.trajectory import Arr, Trajectory, ned_error

NS = 1_000_000_000


@dataclass(frozen=True)
class OutageMetrics:
    rms_h_m: float
    max_h_m: float
    end_h_m: float
    rms_v_m: float
    reconverge_s: float | None

    def as_dict(self) -> dict[str, float | None]:
        return {
            "rms_h_m": self.rms_h_m,
            "max_h_m": self.max_h_m,
            "end_h_m": self.end_h_m,
            "rms_v_m": self.rms_v_m,
            "reconverge_s": self.reconverge_s,
        }


def errors_at_reference(sol: Trajectory, ref: Trajectory) -> tuple[Arr, Arr]:
    """Horizontal and vertical error [m] of ``sol`` at every reference time (NaN if uncovered)."""
    lla = sol.interp_lla(ref.t_ns)
    e = ned_error(lla, ref.lla)
    return np.hypot(e[:, 0], e[:, 1]), np.abs(e[:, 2])


def _rms(x: Arr) -> float:
    return float(np.sqrt(np.mean(x**2))) if len(x) else float("nan")


def outage_metrics(
    sol: Trajectory,
    ref: Trajectory,
    t_start_ns: int,
    t_end_ns: int,
    pre_window_s: float = 60.0,
    min_level_m: float = 0.1,
) -> OutageMetrics:
    """Metrics of one method over one outage (see module docstring)."""
    e_h, e_v = errors_at_reference(sol, ref)
    t = ref.t_ns
    inside = (t >= t_start_ns) & (t <= t_end_ns) & np.isfinite(e_h)
    if not np.any(inside):
        raise ValueError(f"{sol.name}: no solution samples inside the outage")
    pre = (t >= t_start_ns - int(pre_window_s * NS)) & (t < t_start_ns) & np.isfinite(e_h)
    level = max(_rms(e_h[pre]) if np.any(pre) else 0.0, min_level_m)
    after = (t > t_end_ns) & np.isfinite(e_h)
    below = np.nonzero(after & (e_h < 2.0 * level))[0]
    reconverge = float((t[below[0]] - t_end_ns) / NS) if len(below) else None
    last = np.nonzero(inside)[0][-1]
    return OutageMetrics(
        rms_h_m=_rms(e_h[inside]),
        max_h_m=float(np.max(e_h[inside])),
        end_h_m=float(e_h[last]),
        rms_v_m=_rms(e_v[inside]),
        reconverge_s=reconverge,
    )
