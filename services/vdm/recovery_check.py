"""The VDM's gate-rejection recovery is allowed only when GiiNav agrees (``docs/services.md``).

The recovery (``vdm_estimator.core.manager.Recovery``) force-fuses a GNSS sample after every
sample of the stream has been rejected for a while: the right thing after a long outage the
VDM drifted through, and a door for a spoofer who withholds the real fixes and sends false
ones. :class:`GiiNavAgreement` is the check the service hands the resource manager
(``ResourceManager.allow_recovery``): a GNSS position (velocity) may be force-fused only if it
agrees with GiiNav's solution at its stamp, i.e. GiiNav, which fuses the same GNSS through its
own gate from its inertial motion, sees the same place. Agreement, per NED axis::

    |z - (p_giinav + v_giinav * dt)| <= GATE_SIGMA * sqrt(sigma_giinav^2 + sigma_fix^2 + floor^2)

with GiiNav's newest solution no more than ``MAX_AGE_S`` from the sample (``dt`` its age) and
``floor`` covering the antenna lever arm and the extrapolation (``FLOOR_POS_M``,
``FLOOR_VEL_MPS``). Without a GiiNav solution near the stamp the recovery is refused.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from shared import earth
from shared.messages import NavSolution

GATE_SIGMA = 5.0  # agreement gate [sigma]
MAX_AGE_S = 0.5  # largest |GiiNav stamp - sample stamp| [s]
FLOOR_POS_M = 3.0  # position floor [m] (lever arm, extrapolation)
FLOOR_VEL_MPS = 0.5  # velocity floor [m/s]
KEEP = 256  # GiiNav solutions kept (a few seconds at the published rates)


class GiiNavAgreement:
    """GiiNav's recent solutions and the agreement test (``__call__`` is a
    ``RecoveryCheck``). Counters: ``allowed`` and ``refused`` (by reason)."""

    def __init__(self) -> None:
        self.solutions: deque[NavSolution] = deque(maxlen=KEEP)
        self.allowed = 0
        self.refused: dict[str, int] = {"no_giinav": 0, "disagrees": 0}

    def add(self, sol: NavSolution) -> None:
        """One GiiNav solution (in stamp order; an older stamp than the newest is ignored)."""
        if not self.solutions or sol.t_ns > self.solutions[-1].t_ns:
            self.solutions.append(sol)

    def nearest(self, t_ns: int) -> NavSolution | None:
        """GiiNav's solution closest to ``t_ns`` within ``MAX_AGE_S`` (None if none)."""
        best = min(self.solutions, key=lambda s: abs(s.t_ns - t_ns), default=None)
        if best is None or abs(best.t_ns - t_ns) > MAX_AGE_S * 1e9:
            return None
        return best

    def __call__(self, stream: str, t_ns: int, z: np.ndarray, R: np.ndarray) -> bool:
        sol = self.nearest(t_ns)
        if sol is None:
            self.refused["no_giinav"] += 1
            return False
        ok = agrees(stream, sol, t_ns, z, R)
        if ok:
            self.allowed += 1
        else:
            self.refused["disagrees"] += 1
        return ok


def agrees(stream: str, sol: NavSolution, t_ns: int, z: np.ndarray, R: np.ndarray) -> bool:
    """Whether sample ``z`` (``gnss_pos``: lla [rad, rad, m]; ``gnss_vel``: v_n [m/s]) with
    covariance ``R`` (NED) is within the gate of GiiNav's solution ``sol``."""
    dt = (t_ns - sol.t_ns) * 1e-9
    v = np.asarray(sol.v_n, dtype=np.float64)
    if stream == "gnss_pos":
        ref = np.asarray(sol.lla, dtype=np.float64)
        d = earth.lla_to_ned(np.asarray(z, dtype=np.float64), ref) - v * dt
        sig, floor = np.asarray(sol.sigma_pos_ned), FLOOR_POS_M
    elif stream == "gnss_vel":
        d = np.asarray(z, dtype=np.float64) - v
        sig, floor = np.asarray(sol.sigma_vel_n), FLOOR_VEL_MPS
    else:
        return False  # no independent check for other streams: never force-fused
    bound = GATE_SIGMA * np.sqrt(sig**2 + np.diag(R) + floor**2)
    return bool(np.all(np.isfinite(d)) and np.all(np.abs(d) <= bound) and math.isfinite(dt))
