"""Pitot airspeed (complementary sensor): true airspeed along body x (m/s)."""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.messages import Airspeed as AirspeedMsg
from vdm_estimator.core.model import Arr
from vdm_estimator.sensors.base import GeneratedSensor, diag_or


class Airspeed(GeneratedSensor):
    """z = [TAS_x]; R from the message's sigma_mps, else the configured one."""

    name = "airspeed"
    dim = 1
    message = AirspeedMsg

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """(z, R) of a :class:`shared.messages.Airspeed`."""
        self.check(msg)
        z = np.array([msg.tas_mps], dtype=np.float64)
        return z, diag_or(self.noise("sigma_mps", 1), msg.sigma_mps)
