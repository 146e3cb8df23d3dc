"""WGS84 helpers and rotations against independent published values and identities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared import earth
from shared import rotations as rot


def test_normal_gravity_published_values() -> None:
    # NIMA TR8350.2 Table 3.4: equator and pole normal gravity.
    assert earth.normal_gravity(0.0, 0.0) == pytest.approx(9.7803253359, abs=1e-9)
    assert earth.normal_gravity(math.pi / 2, 0.0) == pytest.approx(9.8321849378, abs=1e-9)
    # free-air gradient is about -3.086e-6 s^-2 near the surface
    dg = earth.normal_gravity(0.8, 1000.0) - earth.normal_gravity(0.8, 0.0)
    assert dg == pytest.approx(-3.086e-3, rel=0.01)


def test_radii_of_curvature() -> None:
    m0, n0 = earth.radii(0.0)
    assert n0 == pytest.approx(6378137.0, abs=1e-6)
    assert m0 == pytest.approx(6335439.327, abs=1e-3)
    mp, np_ = earth.radii(math.pi / 2)
    assert mp == pytest.approx(np_, abs=1e-6)  # polar radius of curvature a^2/b
    assert np_ == pytest.approx(earth.A**2 / earth.B, abs=1e-6)


def test_earth_rate_and_transport_rate() -> None:
    w = earth.omega_ie_n(0.0)
    assert np.linalg.norm(w) == pytest.approx(7.292115e-5)
    v = np.array([30.0, 0.0, 0.0])
    wen = earth.omega_en_n(0.0, 0.0, v)
    assert wen[1] == pytest.approx(-30.0 / earth.radii(0.0)[0])


def test_lla_ecef_ned_round_trips() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        lla = np.array([rng.uniform(-1.4, 1.4), rng.uniform(-3, 3), rng.uniform(-100, 5000)])
        back = earth.ecef_to_lla(earth.lla_to_ecef(lla))
        assert np.allclose(back, lla, atol=1e-10 * np.array([1, 1, 1e7]))
        ned = rng.normal(0, 2000, 3)
        assert np.allclose(earth.lla_to_ned(earth.ned_to_lla(ned, lla), lla), ned, atol=1e-6)
        many = earth.lla_to_ned_many(earth.ned_to_lla_many(np.stack([ned] * 2), lla), lla)
        assert np.allclose(many, ned, atol=1e-6)


def test_quaternion_identities() -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        e = np.array([rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)])
        q = rot.quat_from_euler(*e)
        R = rot.quat_to_dcm(q)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.allclose(rot.euler_from_quat(q), e, atol=1e-9)
        assert np.allclose(rot.quat_to_dcm(rot.dcm_to_quat(R)), R, atol=1e-12)
        v = rng.normal(size=3)
        qv = np.concatenate([[0.0], v])
        rotated = rot.quat_mult(rot.quat_mult(q, qv), rot.quat_conj(q))[1:]
        assert np.allclose(rotated, R @ v, atol=1e-12)
        rv = rng.normal(size=3)
        assert np.allclose(rot.quat_log(rot.quat_exp(rv * 0.5)), rv * 0.5, atol=1e-12)
    assert np.allclose(
        rot.skew(np.array([1.0, 2, 3])) @ np.array([4.0, 5, 6]), np.cross([1, 2, 3], [4, 5, 6])
    )


def test_euler_convention_yaw_rotates_north_to_east() -> None:
    R = rot.quat_to_dcm(rot.quat_from_euler(0.0, 0.0, math.pi / 2))
    assert np.allclose(R @ np.array([1.0, 0, 0]), [0, 1, 0], atol=1e-12)


def test_normalize_rejects_zero() -> None:
    with pytest.raises(ValueError, match="cannot normalise"):
        rot.quat_normalize(np.zeros(4))
