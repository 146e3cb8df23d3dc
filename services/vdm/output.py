"""The VDM service's settings and wire output: latency modes, GNSS waiting time, and the
filter state as a :class:`~shared.messages.NavSolution`."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from shared.messages import NavSolution
from vdm_estimator.config import PlatformConfig
from vdm_estimator.core.ekf import EKF

GNSS_STREAMS = ("gnss_pos", "gnss_vel")
#: ``latency`` option: ``predict`` (default) publishes each epoch at once from a predicted copy
#: (:mod:`services.vdm.predictor`), the filter itself waits for GNSS as the offline runner;
#: ``rollback`` sets the GNSS waits to 0 (the filter passes epochs at once and back-propagates
#: late GNSS); ``wait`` publishes the filter's epochs only (up to the GNSS wait_s late).
LATENCY_MODES = ("predict", "rollback", "wait")
DEFAULT_LATENCY = "predict"


def with_gnss_wait(cfg: PlatformConfig, wait_s: float | None) -> PlatformConfig:
    """A copy of ``cfg`` whose GNSS timers wait ``wait_s`` [s] (None or < 0: ``cfg``)."""
    if wait_s is None or wait_s < 0:
        return cfg
    sensors = {n: dataclasses.replace(c, wait_s=wait_s) if n in GNSS_STREAMS else c
               for n, c in cfg.sensors.items()}  # fmt: skip
    return dataclasses.replace(cfg, sensors=sensors)


def nav_solution(ekf: EKF, t_ns: int, source: str, health: int = 0, resets: int = 0) -> NavSolution:
    """The filter state of ``ekf`` stamped ``t_ns`` as a :class:`NavSolution` (1-sigma of the
    error-state blocks pos [m NED], vel [m/s], att [rad]; body rate from the ``omega`` state)."""
    pl = ekf.platform
    lay = pl.layout  # type: ignore[attr-defined]
    x, sd = ekf.x, np.sqrt(np.diag(ekf.P))
    wind = x[lay.sx("wind")] if "wind" in lay.state_blocks else np.zeros(3)
    return NavSolution(
        t_ns=t_ns, source=source, lla=_v(x[lay.sx("pos")]),
        v_n=_v(x[lay.sx("vel")]), q_nb=_v(x[lay.sx("quat")]),
        sigma_pos_ned=_v(sd[lay.sdx("pos")]), sigma_vel_n=_v(sd[lay.sdx("vel")]),
        sigma_att=_v(sd[lay.sdx("att")]), wind_n=_v(wind), n_state=int(x.shape[0]),
        mode="reduced" if getattr(pl, "reduced", False) else "full",
        health=int(health), coasting=bool(ekf.coasting), health_resets=int(resets),
        omega_b=_v(x[lay.sx("omega")]),
    )  # fmt: skip


def _v(a: np.ndarray) -> Any:
    return tuple(a.tolist())
