"""Barometric height (complementary sensor): z = h (m, ellipsoidal; the slowly varying offset is
absorbed by the configured noise)."""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.messages import Baro as BaroMsg
from vdm_estimator.core.model import Arr
from vdm_estimator.sensors.base import GeneratedSensor, diag_or


class Baro(GeneratedSensor):
    """z = [h_m]; R from the message's sigma_m, else the configured one."""

    name = "baro"
    dim = 1
    message = BaroMsg

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """(z, R) of a :class:`shared.messages.Baro`."""
        self.check(msg)
        return np.array([msg.h_m], dtype=np.float64), diag_or(self.noise("sigma_m", 1), msg.sigma_m)
