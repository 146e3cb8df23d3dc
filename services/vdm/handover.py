"""Hand-over from GiiNav to the VDM filter on the graph, as the offline runner does it.

Before the initial state arrives the estimator keeps every sample in arrival order. The
offline runner (``vdm_estimator.navigate.run_navigation``) builds the filter right after the
IMU sample at which GiiNav's hand-over rule held (its stamp is the initial state's ``t_ns``),
with the last command, gyro and airspeed seen up to then, and feeds it every later sample.
:func:`split_at_handover` finds that point in the kept samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shared.messages import Airspeed, ControlCommand, ImuSample, Message
from shared.messages_init import VdmInit
from vdm_estimator.giinav.navigator import VdmInitialState

Item = tuple[str, Message]


@dataclass(frozen=True)
class Handover:
    """What ``build_vdm`` needs besides the state, and the samples to feed afterwards."""

    u0: np.ndarray | None
    omega_b: np.ndarray | None
    tas: float | None
    after: list[Item]


def initial_state(m: VdmInit) -> VdmInitialState:
    """The library's initial state from its wire form."""
    return VdmInitialState(
        t_ns=m.t_ns, lla=np.array(m.lla), v_n=np.array(m.v_n), q_nb=np.array(m.q_nb),
        bias_f=np.array(m.bias_f), bias_w=np.array(m.bias_w),
        covariance=np.array(m.covariance, dtype=np.float64),
        wind_n=np.array(m.wind_n) if len(m.wind_n) == 3 else None,
        wind_cov=np.array(m.wind_cov) if m.wind_cov.shape == (3, 3) else None,
        omega_b=np.array(m.omega_b) if len(m.omega_b) == 3 else None,
    )  # fmt: skip


def split_at_handover(items: Sequence[Item], t_ns: int) -> Handover:
    """Split kept samples (arrival order) at the last IMU sample stamped ``<= t_ns``.

    Returns the last command, gyro sample and airspeed up to and including it and the samples
    after it (all of them if there is no such IMU sample)."""
    cut = -1
    for i in range(len(items) - 1, -1, -1):
        m = items[i][1]
        if isinstance(m, ImuSample) and m.t_ns <= t_ns:
            cut = i
            break
    u0: np.ndarray | None = None
    omega: np.ndarray | None = None
    tas: float | None = None
    for _, m in items[: cut + 1]:
        if isinstance(m, ControlCommand):
            u0 = np.array(m.u, dtype=np.float64)
        elif isinstance(m, ImuSample):
            omega = np.array(m.omega_b)
        elif isinstance(m, Airspeed):
            tas = m.tas_mps
    return Handover(u0, omega, tas, list(items[cut + 1 :]))
