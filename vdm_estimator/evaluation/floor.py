"""The physical floor of GNSS-denied navigation: the wind-oracle dead reckoning.

While GNSS is lost no navigator observes the wind. The oracle knows the **true air-relative
velocity** ``v_n - w_n`` (from truth) and the true position at the outage start, and holds the
**best constant wind** over the outage, chosen by least squares against the truth:

    p_oracle(t) = p(t0) + integral_t0^t (v_n - w_n) dt + w_c (t - t0)

so its error is ``A(t) - w_c (t - t0)`` with ``A(t) = integral_t0^t w_n dt``, and per axis
``w_c = sum A_k tau_k / sum tau_k^2`` (``tau = t - t0``). Whatever wind changes the constant
cannot follow are the floor every navigator faces; on realistic turbulence it is tens of metres
over 5 minutes.

The wind floor knows the wind *of the outage* (the future). A navigator can at best hold what it
knew before: the **held-wind oracle** (``wind_hold``) knows the true air-relative velocity too but
holds the true mean wind of the ``HOLD_WINDOW_S`` before the outage,

    p_hold(t) = p(t0) + integral_t0^t (v_n - w_n) dt + w_pre (t - t0),

so its error ``A(t) - w_pre (t - t0)`` is what the wind's change across the outage start costs
any causal navigator with perfect air data (the slow mean variation and the low-frequency gusts
of the simulator, e.g. 1.6 m/s between the minute before and the 5 minutes of rtf14's first
outage).
"""

from __future__ import annotations

import numpy as np

from shared import earth
from vdm_estimator.evaluation.metrics import NS
from vdm_estimator.evaluation.trajectory import Trajectory

#: averaging window of the held-wind oracle before the outage start [s]
HOLD_WINDOW_S = 60.0


def wind_floor_trajectory(ref: Trajectory, t_start_ns: int, t_end_ns: int) -> Trajectory:
    """The oracle's trajectory over one outage (needs ``ref.v_n`` and ``ref.wind_n``)."""
    w, tau, a = _window_and_integral(ref, t_start_ns, t_end_ns)
    den = float(np.sum(tau**2))
    w_c = (a * tau[:, None]).sum(axis=0) / den
    return _oracle("wind_floor", w, tau, a, w_c)


def _window_and_integral(
    ref: Trajectory, t_start_ns: int, t_end_ns: int
) -> tuple[Trajectory, np.ndarray, np.ndarray]:
    """Reference window, time since its start [s] and the integral A(t) of the true wind [m]."""
    if ref.v_n is None or ref.wind_n is None:
        raise ValueError("the reference carries no velocity/wind truth: no wind floor")
    w = ref.window(t_start_ns, t_end_ns)
    if len(w.t_ns) < 3:
        raise ValueError("too few reference samples inside the outage for the wind floor")
    assert w.wind_n is not None
    tau = (w.t_ns - w.t_ns[0]).astype(np.float64) / NS
    a = np.zeros_like(w.wind_n)
    a[1:] = np.cumsum(0.5 * (w.wind_n[1:] + w.wind_n[:-1]) * np.diff(tau)[:, None], axis=0)
    return w, tau, a


def _oracle(
    name: str, w: Trajectory, tau: np.ndarray, a: np.ndarray, wind: np.ndarray
) -> Trajectory:
    """Truth position in the local NED frame at the outage start, minus the oracle's error
    ``A(t) - wind (t - t0)``."""
    ref_ned = earth.lla_to_ned_many(w.lla, w.lla[0])
    oracle_ned = ref_ned - (a - wind[None, :] * tau[:, None])
    return Trajectory(name, w.t_ns, earth.ned_to_lla_many(oracle_ned, w.lla[0]))


def wind_hold_trajectory(
    ref: Trajectory, t_start_ns: int, t_end_ns: int, window_s: float = HOLD_WINDOW_S
) -> Trajectory:
    """The held-wind oracle over one outage: true air velocity, true mean wind of the
    ``window_s`` before ``t_start_ns`` held constant."""
    w, tau, a = _window_and_integral(ref, t_start_ns, t_end_ns)
    pre = ref.window(t_start_ns - round(window_s * NS), t_start_ns)
    if pre.wind_n is None or len(pre.t_ns) < 2:
        raise ValueError(f"too few reference samples in the {window_s:.0f} s before the outage")
    return _oracle("wind_hold", w, tau, a, pre.wind_n.mean(axis=0))
