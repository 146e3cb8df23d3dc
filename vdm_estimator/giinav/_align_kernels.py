"""Numba kernel of the tilt AHRS's per-sample step (:class:`vdm_estimator.giinav.align.TiltAhrs`).

The same arithmetic as the NumPy reference (``shared.rotations.quat_to_dcm``, ``quat_exp``,
``quat_mult``, ``np.cross``) written element by element, so that one IMU sample costs one
compiled call instead of a dozen small-array NumPy operations.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]


@nb.njit(cache=True)
def tilt_step_k(
    q: Arr,
    bias: Arr,
    dv: Arr,
    f: Arr,
    w: Arr,
    dt: float,
    v: float,
    v_dot: float,
    kp: float,
    ki: float,
) -> None:  # pragma: no cover - compiled
    """One AHRS step over ``dt`` [s], in place on ``q`` (4,) and the gyro ``bias`` (3,) [rad/s].

    Adds the horizontal velocity increment ``(R(q) f dt)[0:2]`` (attitude before the step) to
    ``dv`` (2,) [m/s]. ``f`` [m/s^2], ``w`` [rad/s]: the sample; ``v`` [m/s] the speed of the
    centripetal correction, ``v_dot`` [m/s^2] its rate; ``kp`` [1/s], ``ki`` [1/s^2] the gains.
    """
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    r00 = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    r01 = 2 * (q1 * q2 - q0 * q3)
    r02 = 2 * (q1 * q3 + q0 * q2)
    r10 = 2 * (q1 * q2 + q0 * q3)
    r11 = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    r12 = 2 * (q2 * q3 - q0 * q1)
    r20 = 2 * (q1 * q3 - q0 * q2)
    r21 = 2 * (q2 * q3 + q0 * q1)
    r22 = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    dv[0] += (r00 * f[0] + r01 * f[1] + r02 * f[2]) * dt
    dv[1] += (r10 * f[0] + r11 * f[1] + r12 * f[2]) * dt
    # up direction measured: f - (omega x [v, 0, 0] + [v_dot, 0, 0]), normalised
    u0 = f[0] - v_dot
    u1 = f[1] - w[2] * v
    u2 = f[2] + w[1] * v
    nu = max(math.sqrt(u0 * u0 + u1 * u1 + u2 * u2), 1e-6)
    u0, u1, u2 = u0 / nu, u1 / nu, u2 / nu
    # estimated: -R[2, :]; error e = u_meas x u_est
    b0, b1, b2 = -r20, -r21, -r22
    e0 = u1 * b2 - u2 * b1
    e1 = u2 * b0 - u0 * b2
    e2 = u0 * b1 - u1 * b0
    bias[0] -= ki * e0 * dt
    bias[1] -= ki * e1 * dt
    bias[2] -= ki * e2 * dt
    x = (w[0] - bias[0] + kp * e0) * dt
    y = (w[1] - bias[1] + kp * e1) * dt
    z = (w[2] - bias[2] + kp * e2) * dt
    th = math.sqrt(x * x + y * y + z * z)
    if th < 1e-12:
        p0, p1, p2, p3 = 1.0, 0.5 * x, 0.5 * y, 0.5 * z
        n = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3)
        p0, p1, p2, p3 = p0 / n, p1 / n, p2 / n, p3 / n
    else:
        s = math.sin(0.5 * th) / th
        p0, p1, p2, p3 = math.cos(0.5 * th), s * x, s * y, s * z
    n0 = q0 * p0 - q1 * p1 - q2 * p2 - q3 * p3
    n1 = q0 * p1 + q1 * p0 + q2 * p3 - q3 * p2
    n2 = q0 * p2 - q1 * p3 + q2 * p0 + q3 * p1
    n3 = q0 * p3 + q1 * p2 - q2 * p1 + q3 * p0
    nq = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2 + n3 * n3)
    q[0], q[1], q[2], q[3] = n0 / nq, n1 / nq, n2 / nq, n3 / nq
