"""IMU sensor (VDMNav eq. (17)-(18)): specific force and angular rate at the IMU, with biases.

In the VDM filter the IMU is an observation (the prediction is driven by the commands). Its
samples are interval means stamped at the interval's end (``docs/conventions.md``) and are
compared with the model at the stamp: the model at the interval's middle was measured and not
taken (``docs/estimator.md``, round 7).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.messages import ImuSample
from vdm_estimator.core.model import Arr
from vdm_estimator.sensors.base import GeneratedSensor


class Imu(GeneratedSensor):
    """z = [f_b (m/s^2), omega_b (rad/s)]; R = diag((sigma_f^2 + model_sigma_f^2) x3,
    sigma_w^2 x3).

    The accelerometer rows compare the measured specific force with the *model's* (eq. (17):
    the aerodynamic and propulsive forces of the state's air data and coefficients), so their
    error is the sensor's (``sigma_f``, vibration) plus the force model's (``model_sigma_f``).
    The gyro rows measure the body-rate state itself: the sensor's noise only. With the
    sensor's noise alone the filter took every 10-ms sample as evidence that its model's force
    was exact and bent the air-relative velocity, the angle of attack and the coefficients to
    fit it (docs/estimator.md, round 10)."""

    name = "imu"
    dim = 6
    message = ImuSample
    uses_density = True  # the specific force: with the ISA, a function of the height too
    _R: Arr | None = None  # constant (configured), shared by all samples

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """(z, R) of an :class:`ImuSample`."""
        self.check(msg)
        if self._R is None:
            f2 = self.noise("sigma_f", 3) ** 2 + self.noise("model_sigma_f", 3) ** 2
            self._R = np.diag(np.concatenate([f2, self.noise("sigma_w", 3) ** 2]))
        return np.array([*msg.f_b, *msg.omega_b], dtype=np.float64), self._R
