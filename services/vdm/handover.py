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

from shared.messages import Airspeed, Baro, ControlCommand, ImuSample, Message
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
    baro_h: float | None = None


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

    Returns what the offline runner had seen when GiiNav's rule held right after the IMU sample
    stamped ``t_ns``, chosen by stamp (commands arrive from another process, so their arrival
    order relative to the sensors varies): the last command stamped ``<= t_ns``, the gyro of
    the cut IMU sample, the last airspeed and baro stamped ``< t_ns``; and the samples after
    the cut in arrival order (all of them if there is no such IMU sample)."""
    cut = -1
    for i in range(len(items) - 1, -1, -1):
        m = items[i][1]
        if isinstance(m, ImuSample) and m.t_ns <= t_ns:
            cut = i
            break
    u0 = _latest(items, ControlCommand, t_ns)
    tas = _latest(items, Airspeed, t_ns - 1)
    baro = _latest(items, Baro, t_ns - 1)
    imu = items[cut][1] if cut >= 0 else None
    return Handover(
        None if not isinstance(u0, ControlCommand) else np.array(u0.u, dtype=np.float64),
        np.array(imu.omega_b) if isinstance(imu, ImuSample) else None,
        tas.tas_mps if isinstance(tas, Airspeed) else None,
        list(items[cut + 1 :]),
        baro.h_m if isinstance(baro, Baro) else None,
    )


def _latest(items: Sequence[Item], cls: type[Message], t_max_ns: int) -> Message | None:
    """The sample of type ``cls`` with the largest stamp ``<= t_max_ns`` (None if none)."""
    best: Message | None = None
    for _, m in items:
        if isinstance(m, cls) and m.t_ns <= t_max_ns and (best is None or m.t_ns >= best.t_ns):
            best = m
    return best
