import numpy as np
import pytest

from vdm_estimator.core.ekf import EKF

from .toy import ToyPlatform, ToyPos


def test_predict_matches_discrete_linear_system() -> None:
    P0 = np.diag([4.0, 1.0, 0.01])
    ekf = EKF(ToyPlatform(), np.array([1.0, 2.0, 0.0]), P0)
    dt = 0.01
    ekf.predict(np.array([0.5]), dt)
    assert np.allclose(ekf.x, [1.0 + 2.0 * dt + 0.25 * dt * dt, 2.0 + 0.5 * dt, 0.0])
    Phi = np.array([[1.0, dt, 0], [0, 1, 0], [0, 0, 1]])
    Q = np.diag([0.0, 0.01 * dt, 1e-4 * dt])
    assert np.allclose(ekf.P, Phi @ P0 @ Phi.T + Q)


def test_update_equals_kalman_and_stays_symmetric_pd() -> None:
    P0 = np.array([[4.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 0.01]])
    ekf = EKF(ToyPlatform(), np.zeros(3), P0)
    s = ToyPos()
    s.bind(ekf.platform)
    z, R = np.array([1.0]), np.array([[0.25]])
    res = ekf.update(s, z, R, np.zeros(1), np.zeros(1), np.zeros((1, 3)))
    H = np.array([[1.0, 0, 0]])
    K = P0 @ H.T / (4.0 + 0.25)
    assert res.accepted and res.nis == pytest.approx(1.0 / 4.25)
    assert np.allclose(ekf.x, (K @ z).ravel())
    assert np.allclose(ekf.P, (np.eye(3) - K @ H) @ P0)
    assert np.array_equal(ekf.P, ekf.P.T)
    assert np.all(np.linalg.eigvalsh(ekf.P) > 0)


def test_gate_and_size_errors() -> None:
    ekf = EKF(ToyPlatform(), np.zeros(3), np.eye(3))
    s = ToyPos()
    s.bind(ekf.platform)
    res = ekf.update(
        s, np.array([100.0]), np.array([[0.25]]), np.zeros(1), np.zeros(1), np.zeros((1, 3))
    )
    assert not res.accepted and res.nis > s.gate
    assert np.all(ekf.x == 0.0)
    with pytest.raises(ValueError, match="covariance has shape"):
        EKF(ToyPlatform(), np.zeros(3), np.eye(2))


def test_recovery_inflation_decorrelates_and_survives_absurd_innovations() -> None:
    # Given a correlated covariance
    P0 = np.array([[4.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 0.01]])
    ekf = EKF(ToyPlatform(), np.zeros(3), P0.copy())
    # When element 0 is inflated for an innovation of 3
    ekf.inflate_for(np.array([0]), np.array([3.0]))
    # Then it is decorrelated and its variance grows by 3^2
    assert ekf.P[0, 1] == 0.0 and ekf.P[1, 0] == 0.0
    assert ekf.P[0, 0] == pytest.approx(4.0 + 9.0)
    # And a diverged (huge or non-finite) innovation inflates by a bounded amount, no overflow
    for y in (1e200, np.inf, np.nan):
        ekf.inflate_for(np.array([1]), np.array([y]))
        assert np.isfinite(ekf.P[1, 1]) and ekf.P[1, 1] > 1e11


def test_update_applies_the_platform_constraint() -> None:
    # Given a platform whose third state must stay <= 0, correlated with the observed one
    class Bounded(ToyPlatform):
        def constrain(self, x: np.ndarray) -> None:
            x[2] = min(x[2], 0.0)

    P0 = np.array([[4.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0]])
    ekf = EKF(Bounded(), np.zeros(3), P0)
    s = ToyPos()
    s.bind(ekf.platform)
    # When a measurement pulls it positive
    ekf.update(s, np.array([2.0]), np.array([[0.25]]), np.zeros(1), np.zeros(1), np.zeros((1, 3)))
    # Then the update moved the first state and the constraint clamped the third
    assert ekf.x[0] > 1.0 and ekf.x[2] == 0.0
