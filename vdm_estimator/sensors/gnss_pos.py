"""GNSS position sensor (VDMNav eq. (19)): antenna latitude, longitude, ellipsoidal height.

The innovation and its Jacobian are mapped from (rad, rad, m) into NED metres
(``dN = dlat (M+h)``, ``dE = dlon (N+h) cos lat``, ``dD = -dh``) so that R, the gate and the
receiver's 1-sigma are all in metres.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shared import earth
from shared.messages import GnssPos
from vdm_estimator.core.model import Arr
from vdm_estimator.sensors.base import GeneratedSensor, diag_or


class GnssPosition(GeneratedSensor):
    """z = [lat, lon, h]; R (NED m^2) from the message's sigma_ned, else the configured one."""

    name = "gnss_pos"
    dim = 3
    message = GnssPos

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """(z, R) of a :class:`GnssPos`."""
        self.check(msg)
        return np.array(msg.lla, dtype=np.float64), diag_or(
            self.noise("sigma_ned", 3), msg.sigma_ned
        )

    def observe(self, x: Arr, u: Arr, z: Arr, y_out: Arr, H_out: Arr) -> None:
        """Innovation and Jacobian in NED metres."""
        super().observe(x, u, z, y_out, H_out)
        lat, h = float(self._zhat[0]), float(self._zhat[2])
        m, n = earth.radii(lat)
        scale = np.array([m + h, (n + h) * math.cos(lat), -1.0])
        y_out *= scale
        H_out *= scale[:, None]
