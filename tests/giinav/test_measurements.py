"""Observation Jacobians against central differences through the filter's own retraction."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from shared.rotations import quat_from_euler
from vdm_estimator.giinav import _kernels as kern
from vdm_estimator.giinav import _meas_kernels as mkern
from vdm_estimator.giinav import measurements as meas

LEVER = np.array([0.5, -0.2, -0.3])


def _state() -> np.ndarray:
    x = np.zeros(kern.NX)
    x[0:3] = [0.8, 0.1, 500.0]
    x[3:6] = [20.0, 3.0, -1.0]
    x[6:10] = quat_from_euler(0.3, 0.1, 2.0)
    x[13:16] = [1e-3, 2e-3, -1e-3]
    x[22:25] = [0.1, -0.05, 0.2]
    x[25:28] = [3.0, -2.0, 0.1]
    return x


def _predicted(
    model: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]], x: np.ndarray
) -> np.ndarray:
    # y = z - h(x)  =>  h(x) = -y for a fixed z
    return -model(x)[0]


MODELS = {
    "gnss_pos": lambda x: meas.gnss_position(
        x, 18, np.array([0.8, 0.1, 510.0]), np.ones(3), LEVER, 0.03
    ),
    "gnss_vel": lambda x: meas.gnss_velocity(x, 18, np.array([20.0, 3.0, -1.0]), np.ones(3), LEVER),
    "airspeed": lambda x: meas.airspeed_and_sideslip(x, 18, 22.0, 0.5, 1.0),
}


@pytest.mark.parametrize("name", list(MODELS))
def test_jacobian_matches_central_differences(name: str) -> None:
    model = MODELS[name]
    x0 = _state()
    _, H, _ = model(x0)
    eps = 1e-4
    J = np.zeros_like(H)
    for i in range(18):
        xp, xm = x0.copy(), x0.copy()
        d = np.zeros(18)
        d[i] = eps
        mkern.inject_k(xp, d)
        mkern.inject_k(xm, -d)
        J[:, i] = (_predicted(model, xp) - _predicted(model, xm)) / (2 * eps)
    # the velocity model neglects the (1e-7) dependence of omega_in on position/velocity
    assert np.allclose(J, H, atol=1e-5), np.abs(J - H).max()


def test_numba_models_equal_reference_models() -> None:
    x = _state()
    lla = x[0:3] + np.array([1e-6, 2e-6, 3.0])
    pairs = [
        (
            meas.gnss_position(x, 18, lla, np.ones(3), LEVER, 0.02),
            mkern.gnss_pos_k(x, 18, lla, np.ones(3), LEVER, 0.02),
        ),
        (
            meas.gnss_velocity(x, 18, x[3:6] + 1, np.ones(3), LEVER),
            mkern.gnss_vel_k(x, 18, x[3:6] + 1, np.ones(3), LEVER),
        ),
        (
            meas.airspeed_and_sideslip(x, 18, 22.0, 0.5, 1.0),
            mkern.airspeed_k(x, 18, 22.0, 0.5, 1.0),
        ),
    ]
    for ref, fast in pairs:
        for a, b in zip(ref, fast, strict=True):
            assert np.allclose(a, b, rtol=0, atol=1e-12)


def test_airspeed_needs_wind_states() -> None:
    with pytest.raises(ValueError, match="wind states"):
        meas.airspeed_and_sideslip(_state(), 15, 20.0, 0.5, 1.0)
