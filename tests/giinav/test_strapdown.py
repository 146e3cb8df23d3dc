"""Strapdown mechanisation: Earth model copies, perfect-IMU coasting, batch equivalence."""

from __future__ import annotations

import numpy as np
import pytest

from shared import earth
from shared.rotations import quat_conj, quat_from_euler, quat_log, quat_mult, quat_to_dcm
from vdm_estimator.giinav import _kernels as kern
from vdm_estimator.giinav.strapdown import NavState, Strapdown
from vdm_estimator.giinav.testing import Truth


def _coast(truth: Truth, n: int | None = None) -> np.ndarray:
    x = np.zeros(kern.NX)
    x[0:3], x[3:6], x[6:10] = truth.lla[0], truth.v_n[0], truth.q_nb[0]
    k = truth.f_b.shape[0] if n is None else n
    rows = np.empty((k, 7))
    rows[:, 0] = np.diff(truth.t_ns[: k + 1]) * 1e-9
    rows[:, 1:4], rows[:, 4:7] = truth.f_b[:k], truth.omega_b[:k]
    kern.propagate_k(x, np.eye(15), rows, 0.0, 0.0, False)
    return x


def test_kernel_earth_matches_shared_earth() -> None:
    for lat, h in [(0.0, 0.0), (0.81, 650.0), (-1.2, 4000.0), (1.5, -50.0)]:
        assert kern.gravity_k(lat, h) == earth.normal_gravity(lat, h)
        assert np.allclose(kern.radii_k(lat), earth.radii(lat), rtol=0, atol=1e-9)


def test_perfect_imu_coasts_8_minutes_within_metres(truth_coast: Truth) -> None:
    # Given a perfect IMU on an 8-min manoeuvring flight (turns, climbs, speed changes)
    x = _coast(truth_coast)
    # Then position, velocity and attitude stay on the truth
    err = earth.lla_to_ned(x[0:3], truth_coast.lla[-1])
    assert np.linalg.norm(err) < 3.0
    assert np.linalg.norm(x[3:6] - truth_coast.v_n[-1]) < 0.05
    dq = quat_mult(quat_conj(truth_coast.q_nb[-1]), x[6:10])
    assert np.linalg.norm(quat_log(dq)) < 1e-4
    # and the flight really manoeuvred
    assert np.ptp(truth_coast.euler[:, 0]) > np.radians(20)
    assert np.ptp(truth_coast.lla[:, 2]) > 20.0


def test_stationary_on_rotating_earth_stays_put() -> None:
    lat, h = 0.8, 400.0
    q = quat_from_euler(0.05, -0.02, 1.0)
    R = quat_to_dcm(q)
    f_b = R.T @ np.array([0.0, 0.0, -earth.normal_gravity(lat, h)])
    w_b = R.T @ earth.omega_ie_n(lat)
    x = np.zeros(kern.NX)
    x[0:3], x[6:10] = [lat, 0.3, h], q
    rows = np.tile(np.concatenate([[0.01], f_b, w_b]), (6000, 1))
    kern.propagate_k(x, np.eye(15), rows, 0.0, 0.0, False)
    assert np.linalg.norm(earth.lla_to_ned(x[0:3], np.array([lat, 0.3, h]))) < 0.05
    assert np.linalg.norm(x[3:6]) < 1e-3
    # without the Earth rate in the gyro the solution must drift (the test is sensitive)
    x2 = np.zeros(kern.NX)
    x2[0:3], x2[6:10] = [lat, 0.3, h], q
    rows[:, 4:7] = 0.0
    kern.propagate_k(x2, np.eye(15), rows, 0.0, 0.0, False)
    assert np.linalg.norm(x2[3:6]) > 0.1


def test_non_finite_sample_is_reported() -> None:
    x = np.zeros(kern.NX)
    x[6] = 1.0
    rows = np.array([[0.01, 0.0, np.nan, -9.8, 0.0, 0.0, 0.0]])
    assert np.isnan(kern.propagate_k(x, np.eye(15), rows, 0.0, 0.0, True))


def test_public_strapdown_matches_kernel_and_steps(truth_coast: Truth) -> None:
    st = NavState(
        truth_coast.lla[0], truth_coast.v_n[0], truth_coast.q_nb[0], np.zeros(3), np.zeros(3)
    )
    a, b = Strapdown(int(truth_coast.t_ns[0]), st), Strapdown(int(truth_coast.t_ns[0]), st)
    a.run(truth_coast.t_ns[1:501], truth_coast.f_b[:500], truth_coast.omega_b[:500])
    for k in range(500):
        b.step(int(truth_coast.t_ns[k + 1]), truth_coast.f_b[k], truth_coast.omega_b[k])
    assert np.array_equal(a.state().lla, b.state().lla)
    assert np.array_equal(_coast(truth_coast, 500)[0:10], a.x[0:10])
    with pytest.raises(ValueError, match="increase"):
        a.run(truth_coast.t_ns[1:3], truth_coast.f_b[:2], truth_coast.omega_b[:2])
