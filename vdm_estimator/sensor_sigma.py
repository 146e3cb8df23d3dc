"""The one rule for measurement sigmas (``docs/log-format.md``, "Sensor sigmas").

A message carries the 1-sigma its receiver reported; ``0`` means the receiver gave none (the
importers write 0 when the source log has no sigma). The filters use the message's sigma where
it is positive, else the platform config's (``sensors.<name>.sigma_*``). The VDM sensors
(``vdm_estimator/sensors``) and every place that feeds GiiNav (``navigate``, ``identify``, the
GiiNav service) apply this rule through :func:`sigma_or` / :func:`config_sigma`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from vdm_estimator.config import PlatformConfig

Arr = npt.NDArray[np.float64]
#: the sigma an importer writes when the source gives none: the config's sigma applies
NO_SIGMA = 0.0

#: the config key of each sensor's measurement sigma
SIGMA_KEYS = {
    "gnss_pos": "sigma_ned",
    "gnss_vel": "sigma_n",
    "baro": "sigma_m",
    "airspeed": "sigma_mps",
    "rpm": "sigma_rpm",
}


def sigma_or(msg_sigma: Sequence[float] | float | Arr, config_sigma: Arr) -> Arr:
    """The message's 1-sigma where positive, else the configured one (shape of ``config``)."""
    ms = np.broadcast_to(np.asarray(msg_sigma, dtype=np.float64), config_sigma.shape)
    return np.where(ms > 0.0, ms, config_sigma)


def config_sigma(cfg: PlatformConfig, sensor: str, size: int) -> Arr:
    """The configured 1-sigma of ``sensor`` as a (size,) vector (a scalar is broadcast)."""
    v = np.asarray(cfg.sensors[sensor].noise[SIGMA_KEYS[sensor]], dtype=np.float64)
    if v.size not in (1, size):
        raise ValueError(f"sensors.{sensor}.{SIGMA_KEYS[sensor]}: expected 1 or {size} values")
    return np.broadcast_to(v, (size,)).copy()


class GnssSigmas:
    """The rule applied to GNSS messages of one platform (what GiiNav is fed)."""

    def __init__(self, cfg: PlatformConfig) -> None:
        self.pos = config_sigma(cfg, "gnss_pos", 3)
        self.vel = config_sigma(cfg, "gnss_vel", 3)

    def position(self, msg_sigma: Sequence[float]) -> Arr:
        """1-sigma NED [m] of a GNSS position message."""
        return sigma_or(msg_sigma, self.pos)

    def velocity(self, msg_sigma: Sequence[float]) -> Arr:
        """1-sigma NED [m/s] of a GNSS velocity message."""
        return sigma_or(msg_sigma, self.vel)
