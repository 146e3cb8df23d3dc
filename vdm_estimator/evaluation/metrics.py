"""Outage metrics of the paper's Table I and more (VDMNav Sec. V).

For each outage ``[t_start, t_end)`` (half-open, as GNSS is withheld: the sample at ``t_end``
already has the first returning fix) and each method:

- ``rms_h_m``: RMS of the horizontal absolute trajectory error over the outage (Table I "RMS");
- ``max_h_m``: its maximum (Table I "Max");
- ``end_h_m``: the horizontal error at the end of the outage;
- ``rms_v_m``: RMS of the vertical error over the outage;
- ``reconverge_s``: time after GNSS returns until the horizontal error is back under twice its
  pre-outage level (RMS over the ``pre_window_s`` before the outage, at least ``min_level_m``);
  ``None`` when it never is within the data, or when the method had diverged (``diverged``:
  a non-finite or a > 10 km error inside the outage, or a pre-outage level over 100 m);
- ``nees_pos_h``, ``nees_vel_h``: normalised estimation error squared per degree of freedom of
  the horizontal position and velocity over the outage, ``mean((e_N/s_N)^2 + (e_E/s_E)^2) / 2``
  with the method's own 1-sigma (1 is an honest covariance; ``None`` without a sigma); against a
  reference with its own position sigma (GNSS fixes) the two variances add.

Errors are evaluated at the reference's time stamps, the method's positions interpolated linearly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from vdm_estimator.evaluation.trajectory import Arr, Trajectory, ned_error

NS = 1_000_000_000


@dataclass(frozen=True)
class OutageMetrics:
    rms_h_m: float
    max_h_m: float
    end_h_m: float
    rms_v_m: float
    reconverge_s: float | None
    diverged: bool = False
    nees_pos_h: float | None = None
    nees_vel_h: float | None = None

    def as_dict(self) -> dict[str, float | bool | None]:
        return {
            "rms_h_m": self.rms_h_m,
            "max_h_m": self.max_h_m,
            "end_h_m": self.end_h_m,
            "rms_v_m": self.rms_v_m,
            "reconverge_s": self.reconverge_s,
            "diverged": self.diverged,
            "nees_pos_h": self.nees_pos_h,
            "nees_vel_h": self.nees_vel_h,
        }


#: an error above this inside the outage, or a pre-outage level above PRE_DIVERGED_M, is a
#: diverged solution (no reconvergence time is reported for it) [m]
DIVERGED_M = 10_000.0
PRE_DIVERGED_M = 100.0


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
    span = (t >= t_start_ns) & (t < t_end_ns)
    inside = span & np.isfinite(e_h)
    if not np.any(inside):
        raise ValueError(f"{sol.name}: no solution samples inside the outage")
    pre = (t >= t_start_ns - int(pre_window_s * NS)) & (t < t_start_ns) & np.isfinite(e_h)
    pre_level = _rms(e_h[pre]) if np.any(pre) else 0.0
    level = max(pre_level, min_level_m)
    diverged = bool(
        np.any(span & ~np.isfinite(e_h) & _covered(sol, t))
        or float(np.max(e_h[inside])) > DIVERGED_M
        or pre_level > PRE_DIVERGED_M
    )
    after = (t >= t_end_ns) & np.isfinite(e_h)
    below = np.nonzero(after & (e_h < 2.0 * level))[0]
    reconverge = float((t[below[0]] - t_end_ns) / NS) if len(below) and not diverged else None
    last = np.nonzero(inside)[0][-1]
    return OutageMetrics(
        rms_h_m=_rms(e_h[inside]),
        max_h_m=float(np.max(e_h[inside])),
        end_h_m=float(e_h[last]),
        rms_v_m=_rms(e_v[inside]),
        reconverge_s=reconverge,
        diverged=diverged,
        nees_pos_h=_nees_h(sol, ref, inside, sol.lla, sol.sigma_pos, "pos"),
        nees_vel_h=_nees_h(sol, ref, inside, sol.v_n, sol.sigma_vel, "vel"),
    )


def _covered(sol: Trajectory, t: npt.NDArray[np.int64]) -> npt.NDArray[np.bool_]:
    return (t >= sol.t_ns[0]) & (t <= sol.t_ns[-1]) if len(sol.t_ns) else np.zeros(len(t), bool)


def _nees_h(
    sol: Trajectory, ref: Trajectory, inside: npt.NDArray[np.bool_], value: Arr | None,
    sigma: Arr | None, what: str,
) -> float | None:  # fmt: skip
    """Horizontal NEES per degree of freedom of ``what`` (pos / vel) over ``inside``."""
    if value is None or sigma is None:
        return None
    t = ref.t_ns[inside]
    s = sol.interp(sigma, t)
    if what == "pos" and ref.sigma_pos is not None:  # a noisy reference (GNSS fixes)
        s = np.sqrt(s**2 + ref.sigma_pos[inside] ** 2)
    if what == "pos":
        e = ned_error(sol.interp_lla(t), ref.lla[inside])
    else:
        if ref.v_n is None:
            return None
        e = sol.interp(value, t) - ref.v_n[inside]
    z = (e[:, 0] / s[:, 0]) ** 2 + (e[:, 1] / s[:, 1]) ** 2
    z = z[np.isfinite(z)]
    return float(np.mean(z) / 2.0) if len(z) else None
