"""GNSS velocity sensor (VDMNav eq. (20)): antenna velocity in NED."""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.messages import GnssVel
from vdm_estimator.core.model import Arr
from vdm_estimator.sensors.base import GeneratedSensor, diag_or


class GnssVelocity(GeneratedSensor):
    """z = v_n of the antenna (m/s); R from the message's sigma_n, else the configured one."""

    name = "gnss_vel"
    dim = 3
    message = GnssVel

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """(z, R) of a :class:`GnssVel`."""
        self.check(msg)
        return np.array(msg.v_n, dtype=np.float64), diag_or(self.noise("sigma_n", 3), msg.sigma_n)
