"""Propeller speed (complementary sensor): rev/min, observing the actuator state n (rev/s)."""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.messages import Rpm as RpmMsg
from vdm_estimator.core.model import Arr
from vdm_estimator.sensors.base import GeneratedSensor, diag_or


class Rpm(GeneratedSensor):
    """z = [rpm]; R from the message's sigma_rpm, else the configured one."""

    name = "rpm"
    dim = 1
    message = RpmMsg

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """(z, R) of a :class:`shared.messages.Rpm`."""
        self.check(msg)
        return np.array([msg.rpm], dtype=np.float64), diag_or(
            self.noise("sigma_rpm", 1), msg.sigma_rpm
        )
