"""Quaternion algebra as sympy matrices (scalar first, Hamilton product; VDMNav eq. (3))."""

from __future__ import annotations

import sympy as sp


def quat_mult(p: sp.Matrix, q: sp.Matrix) -> sp.Matrix:
    """Hamilton product p (x) q of two (4, 1) quaternions."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return sp.Matrix(
        [
            p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
        ]
    )


def quat_to_dcm(q: sp.Matrix) -> sp.Matrix:
    """R_nb(q) (3, 3) of a unit quaternion q_nb, homogeneous form."""
    q0, q1, q2, q3 = q
    return sp.Matrix(
        [
            [q0**2 + q1**2 - q2**2 - q3**2, 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
            [2 * (q1 * q2 + q0 * q3), q0**2 - q1**2 + q2**2 - q3**2, 2 * (q2 * q3 - q0 * q1)],
            [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), q0**2 - q1**2 - q2**2 + q3**2],
        ]
    )


def skew(v: sp.Matrix) -> sp.Matrix:
    """Skew-symmetric (3, 3) matrix with skew(v) @ w = v x w."""
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def right_tangent(q: sp.Matrix) -> sp.Matrix:
    """d/d(dtheta) of q (x) Exp(dtheta) at dtheta = 0, (4, 3) (body-frame perturbation)."""
    q0, q1, q2, q3 = q
    half = sp.Rational(1, 2)
    return half * sp.Matrix([[-q1, -q2, -q3], [q0, -q3, q2], [q3, q0, -q1], [-q2, q1, q0]])
