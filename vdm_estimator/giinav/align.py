"""In-air alignment without magnetometer: tilt AHRS + Gaussian-sum yaw filter on GNSS velocity.

* :class:`TiltAhrs` integrates the gyros into ``q_nb`` (yaw arbitrary) and corrects roll/pitch
  towards the accelerometer's gravity direction after removing the kinematic acceleration
  ``a_b = omega_b x [V, 0, 0] + [V_dot, 0, 0]`` (centripetal from the turn rate and the speed V:
  true airspeed when available, else GNSS speed; V_dot from GNSS speed).
* GNSS velocity is used as if current (latency is not compensated during alignment; 0.1-0.3 s
  latency costs little because the EKF takes over after hand-over).
* :class:`YawGsf` runs ``n_models`` small EKFs, state ``[v_N, v_E, delta]`` where the hypothesis
  attitude is ``R_i = R_z(delta_i) R_ahrs`` (a yaw rotation of the AHRS frame leaves roll and pitch
  unchanged). Each predicts horizontal velocity from ``R_i f_b`` and is corrected by GNSS
  velocity; weights are multiplied by the Gaussian likelihood of the innovation. The yaw is the
  weighted circular mean and its sigma includes the spread of the hypotheses.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from shared.rotations import euler_from_quat, quat_from_euler
from vdm_estimator.giinav._align_kernels import tilt_step_k

Arr = npt.NDArray[np.float64]


def _wrap(a: Arr | float) -> Arr:
    return np.asarray((np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi)


class TiltAhrs:
    """Complementary-filter AHRS for roll/pitch (gain ``kp`` [1/s], bias gain ``ki`` [1/s^2])."""

    def __init__(self, kp: float = 0.3, ki: float = 0.005) -> None:
        self.kp, self.ki = kp, ki
        self.q: Arr | None = None
        self.bias = np.zeros(3)
        self.speed = 0.0
        self.speed_dot = 0.0
        self.t_ns = 0
        self.tas: float | None = None
        self.tas_t_ns = 0
        self._dv_scratch = np.zeros(2)

    def _up_meas(self, f_b: Arr, omega_b: Arr) -> Arr:
        fresh = self.tas is not None and self.t_ns - self.tas_t_ns < 1_000_000_000
        v = self.tas if fresh and self.tas is not None else self.speed
        a_b = np.cross(omega_b, np.array([v, 0.0, 0.0]))
        a_b[0] += self.speed_dot
        u = f_b - a_b
        return np.asarray(u / max(float(np.linalg.norm(u)), 1e-6))

    def set_speed(self, speed: float, speed_dot: float) -> None:
        """GNSS speed [m/s] and its rate [m/s^2] for the kinematic-acceleration correction."""
        self.speed, self.speed_dot = speed, speed_dot

    def set_airspeed(self, t_ns: int, tas: float) -> None:
        """True airspeed [m/s]; preferred over GNSS speed for the centripetal term (wind)."""
        self.tas, self.tas_t_ns = tas, t_ns

    def process_imu(self, t_ns: int, f_b: Arr, omega_b: Arr, dv: Arr | None = None) -> None:
        """One IMU sample (interval averages, stamped at the interval end).

        ``dv`` (2,) [m/s], if given, accumulates the horizontal velocity increment
        ``(R(q) f_b dt)[0:2]`` with the attitude before this step (the GSF's input).
        """
        if self.q is None:
            u = self._up_meas(f_b, omega_b)  # u = -g_b / |g|
            roll = math.atan2(-u[1], -u[2])
            pitch = math.atan2(u[0], math.hypot(u[1], u[2]))
            self.q = np.array(quat_from_euler(roll, pitch, 0.0), dtype=np.float64)
            self.t_ns = t_ns
            return
        dt = (t_ns - self.t_ns) * 1e-9
        self.t_ns = t_ns
        fresh = self.tas is not None and t_ns - self.tas_t_ns < 1_000_000_000
        v = self.tas if fresh and self.tas is not None else self.speed
        f = np.asarray(f_b, dtype=np.float64)
        w = np.asarray(omega_b, dtype=np.float64)
        acc = self._dv_scratch if dv is None else dv
        tilt_step_k(self.q, self.bias, acc, f, w, dt, float(v), float(self.speed_dot), self.kp,
                    self.ki)  # fmt: skip


class YawGsf:
    """Gaussian sum of yaw hypotheses fed by horizontal GNSS velocity."""

    def __init__(self, n_models: int = 8, accel_noise: float = 0.7, yaw_rate_noise: float = 0.005):
        if n_models < 3:
            raise ValueError(f"YawGsf needs >= 3 models, got {n_models}")
        self.m = n_models
        self.qa, self.qy = accel_noise, yaw_rate_noise
        self.s: Arr | None = None  # (m, 3): vN, vE, delta
        self.P = np.zeros((n_models, 3, 3))
        self.w = np.full(n_models, 1.0 / n_models)
        self.dv = np.zeros(2)  # accumulated horizontal delta-v in the AHRS frame
        self.dt_acc = 0.0

    def accumulate(self, R_ahrs: Arr, f_b: Arr, dt: float) -> None:
        """Add one IMU interval's velocity increment (AHRS-frame, horizontal)."""
        self.dv += (R_ahrs @ f_b)[0:2] * dt
        self.dt_acc += dt

    def update(self, v_ne: Arr, sigma: float) -> None:
        """Predict all models with the accumulated increment, then fuse GNSS [vN, vE]."""
        if self.s is None:
            self.s = np.zeros((self.m, 3))
            self.s[:, 0:2] = v_ne
            self.s[:, 2] = 2.0 * math.pi * np.arange(self.m) / self.m
            sd = math.pi / self.m
            self.P[:] = np.diag([sigma**2 + 0.25, sigma**2 + 0.25, sd**2])
            self.dv[:], self.dt_acc = 0.0, 0.0
            return
        c, s = np.cos(self.s[:, 2]), np.sin(self.s[:, 2])
        dn = c * self.dv[0] - s * self.dv[1]
        de = s * self.dv[0] + c * self.dv[1]
        self.s[:, 0] += dn
        self.s[:, 1] += de
        F = np.tile(np.eye(3), (self.m, 1, 1))
        F[:, 0, 2], F[:, 1, 2] = -de, dn
        Q = np.diag([self.qa**2 * self.dt_acc] * 2 + [self.qy**2 * self.dt_acc])
        self.P = F @ self.P @ F.transpose(0, 2, 1) + Q
        self.dv[:], self.dt_acc = 0.0, 0.0
        y = v_ne[None, :] - self.s[:, 0:2]
        S = self.P[:, 0:2, 0:2] + np.eye(2) * sigma**2
        Sinv = np.linalg.inv(S)
        Kg = self.P[:, :, 0:2] @ Sinv
        self.s += np.einsum("mij,mj->mi", Kg, y)
        IKH = np.tile(np.eye(3), (self.m, 1, 1))
        IKH[:, :, 0:2] -= Kg
        self.P = IKH @ self.P
        self.P = 0.5 * (self.P + self.P.transpose(0, 2, 1))
        nis = np.einsum("mi,mij,mj->m", y, Sinv, y)
        lik = np.exp(-0.5 * (nis - nis.min())) / np.sqrt(np.linalg.det(S))
        w = self.w * lik
        self.w = np.maximum(w / w.sum(), 1e-4)
        self.w /= self.w.sum()
        self.s[:, 2] = _wrap(self.s[:, 2])

    def delta(self) -> tuple[float, float]:
        """Mixture yaw offset [rad] (relative to the AHRS yaw) and its sigma [rad]."""
        if self.s is None:
            return 0.0, math.pi
        d = self.s[:, 2]
        mean = math.atan2(float(self.w @ np.sin(d)), float(self.w @ np.cos(d)))
        var = float(self.w @ (self.P[:, 2, 2] + _wrap(d - mean) ** 2))
        return mean, math.sqrt(var)


class InAirAligner:
    """Roll/pitch + yaw alignment in flight; ``aligned`` when the yaw sigma < ``yaw_sigma_ok``.

    ``min_speed`` [m/s]: GNSS speed below which yaw is not updated (no heading information).
    """

    def __init__(
        self,
        yaw_sigma_ok: float = math.radians(5.0),
        min_speed: float = 5.0,
        hold_updates: int = 10,
    ) -> None:
        self.ahrs = TiltAhrs()
        self.gsf = YawGsf()
        self.yaw_sigma_ok, self.min_speed, self.hold = yaw_sigma_ok, min_speed, hold_updates
        self._ok_count = 0
        self._last_v: Arr | None = None
        self._last_t = 0
        self.aligned = False

    def process_imu(self, t_ns: int, f_b: Arr, omega_b: Arr) -> None:
        """IMU sample: f_b [m/s^2], omega_b [rad/s] at t_ns."""
        if self.ahrs.q is not None:
            self.gsf.dt_acc += (t_ns - self.ahrs.t_ns) * 1e-9
            self.ahrs.process_imu(t_ns, f_b, omega_b, self.gsf.dv)
        else:
            self.ahrs.process_imu(t_ns, f_b, omega_b)

    def process_gnss_vel(self, t_ns: int, v_n: Arr, sigma: float) -> None:
        """GNSS velocity [m/s, NED] with 1-sigma [m/s]; updates speed correction and the GSF."""
        v_n = np.asarray(v_n, float)
        speed = float(np.linalg.norm(v_n))
        if self._last_v is not None and t_ns > self._last_t:
            dts = (t_ns - self._last_t) * 1e-9
            self.ahrs.set_speed(speed, (speed - float(np.linalg.norm(self._last_v))) / dts)
        self._last_v, self._last_t = v_n, t_ns
        if self.ahrs.q is None:
            return
        if speed < self.min_speed:
            self.gsf.dv[:], self.gsf.dt_acc = 0.0, 0.0
            return
        self.gsf.update(v_n[0:2], max(sigma, 0.2))
        _, sd = self.gsf.delta()
        self._ok_count = self._ok_count + 1 if sd < self.yaw_sigma_ok else 0
        if self._ok_count >= self.hold:
            self.aligned = True

    def yaw(self) -> tuple[float, float]:
        """Yaw [rad] and its sigma [rad]."""
        d, sd = self.gsf.delta()
        if self.ahrs.q is None:
            return 0.0, math.pi
        return float(_wrap(euler_from_quat(self.ahrs.q)[2] + d)), sd

    def q_nb(self) -> Arr:
        """Best attitude: AHRS roll/pitch with the mixture yaw, shape (4,)."""
        if self.ahrs.q is None:
            raise RuntimeError("InAirAligner.q_nb: no IMU sample yet")
        e = euler_from_quat(self.ahrs.q)
        return quat_from_euler(float(e[0]), float(e[1]), self.yaw()[0])
