"""Quaternions (scalar first, Hamilton) and rotation matrices. See ``docs/conventions.md``.

``q_nb`` rotates body vectors into NED: ``x_n = quat_to_dcm(q_nb) @ x_b``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]


def skew(v: Vec) -> Vec:
    """Skew-symmetric matrix [v x], shape (3, 3)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quat_mult(p: Vec, q: Vec) -> Vec:
    """Hamilton product p (x) q, shape (4,)."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return np.array(
        [
            p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
        ]
    )


def quat_conj(q: Vec) -> Vec:
    """Conjugate (inverse of a unit quaternion)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_normalize(q: Vec) -> Vec:
    """Unit quaternion with non-negative scalar part."""
    n = float(np.linalg.norm(q))
    if not np.isfinite(n) or n == 0.0:
        raise ValueError(f"cannot normalise quaternion {q!r}")
    q = q / n
    return q if q[0] >= 0.0 else -q


def quat_to_dcm(q: Vec) -> Vec:
    """Rotation matrix R(q), shape (3, 3)."""
    q0, q1, q2, q3 = q
    return np.array(
        [
            [
                q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
                2 * (q1 * q2 - q0 * q3),
                2 * (q1 * q3 + q0 * q2),
            ],
            [
                2 * (q1 * q2 + q0 * q3),
                q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
                2 * (q2 * q3 - q0 * q1),
            ],
            [
                2 * (q1 * q3 - q0 * q2),
                2 * (q2 * q3 + q0 * q1),
                q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
            ],
        ]
    )


def dcm_to_quat(R: Vec) -> Vec:
    """Quaternion of a rotation matrix (Shepperd's method), scalar part >= 0."""
    tr = float(np.trace(R))
    cands = [tr, float(R[0, 0]), float(R[1, 1]), float(R[2, 2])]
    i = int(np.argmax(cands))
    if i == 0:
        s = math.sqrt(1.0 + tr) * 2.0
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif i == 1:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2.0
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif i == 2:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2.0
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2.0
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    return quat_normalize(np.array(q, dtype=float))


def quat_exp(rotvec: Vec) -> Vec:
    """Exp map: unit quaternion of the rotation vector ``rotvec`` [rad]."""
    th = float(np.linalg.norm(rotvec))
    if th < 1e-12:
        return quat_normalize(np.array([1.0, 0.5 * rotvec[0], 0.5 * rotvec[1], 0.5 * rotvec[2]]))
    s = math.sin(0.5 * th) / th
    return np.array([math.cos(0.5 * th), s * rotvec[0], s * rotvec[1], s * rotvec[2]])


def quat_log(q: Vec) -> Vec:
    """Log map: rotation vector [rad] of a unit quaternion, shape (3,)."""
    q = quat_normalize(q)
    v = q[1:]
    sn = float(np.linalg.norm(v))
    if sn < 1e-12:
        return 2.0 * v
    return 2.0 * math.atan2(sn, float(q[0])) * v / sn


def quat_from_euler(roll: float, pitch: float, yaw: float) -> Vec:
    """q_nb from aerospace Z-Y-X Euler angles (yaw, then pitch, then roll) [rad]."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return quat_normalize(
        np.array(
            [
                cr * cp * cy + sr * sp * sy,
                sr * cp * cy - cr * sp * sy,
                cr * sp * cy + sr * cp * sy,
                cr * cp * sy - sr * sp * cy,
            ]
        )
    )


def euler_from_quat(q: Vec) -> Vec:
    """[roll, pitch, yaw] [rad] of q_nb (Z-Y-X convention), shape (3,)."""
    R = quat_to_dcm(q)
    roll = math.atan2(R[2, 1], R[2, 2])
    pitch = -math.asin(max(-1.0, min(1.0, float(R[2, 0]))))
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def quat_to_dcm_many(q: Vec) -> Vec:
    """Vectorised :func:`quat_to_dcm`: ``R_nb`` (N, 3, 3) of unit quaternions ``q`` (N, 4)."""
    q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    R = np.empty((len(q), 3, 3))
    R[:, 0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    R[:, 0, 1] = 2 * (q1 * q2 - q0 * q3)
    R[:, 0, 2] = 2 * (q1 * q3 + q0 * q2)
    R[:, 1, 0] = 2 * (q1 * q2 + q0 * q3)
    R[:, 1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    R[:, 1, 2] = 2 * (q2 * q3 - q0 * q1)
    R[:, 2, 0] = 2 * (q1 * q3 - q0 * q2)
    R[:, 2, 1] = 2 * (q2 * q3 + q0 * q1)
    R[:, 2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return R
