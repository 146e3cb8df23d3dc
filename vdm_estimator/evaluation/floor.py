"""The physical floor of GNSS-denied navigation: the wind-oracle dead reckoning.

While GNSS is lost no navigator observes the wind. The oracle knows the **true air-relative
velocity** ``v_n - w_n`` (from truth) and the true position at the outage start, and holds the
**best constant wind** over the outage, chosen by least squares against the truth:

    p_oracle(t) = p(t0) + integral_t0^t (v_n - w_n) dt + w_c (t - t0)

so its error is ``A(t) - w_c (t - t0)`` with ``A(t) = integral_t0^t w_n dt``, and per axis
``w_c = sum A_k tau_k / sum tau_k^2`` (``tau = t - t0``). Whatever wind changes the constant
cannot follow are the floor every navigator faces; on realistic turbulence it is tens of metres
over 5 minutes.
"""

from __future__ import annotations

import numpy as np

from shared import earth
from vdm_estimator.evaluation.metrics import NS
from vdm_estimator.evaluation.trajectory import Trajectory


def wind_floor_trajectory(ref: Trajectory, t_start_ns: int, t_end_ns: int) -> Trajectory:
    """The oracle's trajectory over one outage (needs ``ref.v_n`` and ``ref.wind_n``)."""
    if ref.v_n is None or ref.wind_n is None:
        raise ValueError("the reference carries no velocity/wind truth: no wind floor")
    w = ref.window(t_start_ns, t_end_ns)
    if len(w.t_ns) < 3:
        raise ValueError("too few reference samples inside the outage for the wind floor")
    assert w.wind_n is not None and w.v_n is not None
    tau = (w.t_ns - w.t_ns[0]).astype(np.float64) / NS
    dt = np.diff(tau)
    # A(t): trapezoidal integral of the true wind
    a = np.zeros_like(w.wind_n)
    a[1:] = np.cumsum(0.5 * (w.wind_n[1:] + w.wind_n[:-1]) * dt[:, None], axis=0)
    den = float(np.sum(tau**2))
    w_c = (a * tau[:, None]).sum(axis=0) / den
    # truth position in the local NED frame at the outage start, minus the oracle's error
    ref_ned = earth.lla_to_ned_many(w.lla, w.lla[0])
    oracle_ned = ref_ned - (a - w_c[None, :] * tau[:, None])
    lla = earth.ned_to_lla_many(oracle_ned, w.lla[0])
    return Trajectory("wind_floor", w.t_ns, lla)
