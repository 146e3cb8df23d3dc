"""Consider states and the heading policy of the VDM update (``core/ekf.py``, ``tuning.py``).

Coasting, the coefficients (and, when configured, the gyro bias) are consider states: an update
uses them with their covariance but leaves them unchanged; ``model_heading`` decides whether a
model-based observation (the IMU's accelerometer rows, the pitot, ...) may turn the heading.
Either way the covariance is the exact Joseph covariance of the gain used (checked against
numpy), so ``P`` stays honest.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from shared.rotations import euler_from_quat, quat_conj, quat_log, quat_mult
from vdm_estimator.config import CONFIG_DIR, ConfigError, load_platform_config
from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.initialise import initial_state
from vdm_estimator.platforms import load_platform
from vdm_estimator.sensors import build_sensors

from .conventional import Nav

ON = {"value": True, "unit": "-", "description": "test"}


def _config(tmp: Path, coasting: dict[str, object]) -> Path:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    raw["filter"]["coasting"] = coasting
    p = tmp / "tp2_consider.yaml"
    p.write_text(yaml.safe_dump(raw, sort_keys=False))
    return p


ACC_ONLY = np.array([0.4, -0.6, 0.3, 0.0, 0.0, 0.0])  # accelerometer innovation only
BOTH = np.array([0.4, -0.6, 0.3, 0.01, -0.02, 0.015])


def _imu_setup(
    cfg_path: Path | str, coasting: bool, innovation: np.ndarray
) -> tuple[EKF, Any, np.ndarray, np.ndarray, np.ndarray]:
    """A filter at a consistent state and an IMU measurement with the given innovation:
    ``(ekf, imu sensor, u, z, R)``."""
    cfg = load_platform_config(cfg_path)
    pl = load_platform(cfg)
    u = np.array([0.6, 0.05, -0.1, 0.02])
    x, P = initial_state(pl, Nav(), u, omega_b=np.array([0.05, 0.02, 0.1]), tas=22.0)
    ekf = EKF(pl, x, P)
    ekf.coasting = coasting
    imu = next(s for s in build_sensors(cfg) if s.name == "imu")
    imu.bind(pl)
    y, H = np.zeros(6), np.zeros((6, pl.n_dx))
    imu.observe(ekf.x, u, np.zeros(6), y, H)  # y = -h(x): z = h(x) + innovation
    R = np.diag([0.25**2] * 3 + [0.002**2] * 3)
    return ekf, imu, u, -y + innovation, R


def _imu_update(
    cfg_path: Path | str, coasting: bool, innovation: np.ndarray = ACC_ONLY
) -> tuple[EKF, np.ndarray, np.ndarray]:
    """One IMU update with the given innovation; returns the filter, the state and the
    covariance before."""
    ekf, imu, u, z, R = _imu_setup(cfg_path, coasting, innovation)
    x0, P0 = ekf.x.copy(), ekf.P.copy()
    y, H = np.zeros(6), np.zeros((6, ekf.platform.n_dx))
    assert ekf.update(imu, z, R, u, y, H).accepted
    return ekf, x0, P0


def _turn_about_down(x1: np.ndarray, x0: np.ndarray, q0: int) -> float:
    """The rotation from ``x0``'s attitude to ``x1``'s about the local vertical [rad]
    (NED-frame rotation vector of ``q1 q0^-1``, down component)."""
    dq = quat_mult(x1[q0 : q0 + 4], quat_conj(x0[q0 : q0 + 4]))
    return float(quat_log(dq)[2])


def _roll_pitch(x: np.ndarray, q0: int) -> np.ndarray:
    return np.asarray(euler_from_quat(x[q0 : q0 + 4])[:2])


def test_coasting_holds_coefficients_and_gyro_bias_and_heading(tmp_path: Path) -> None:
    path = _config(tmp_path, {"consider_gyro_bias": ON, "model_heading": "aided"})
    ekf, x0, _ = _imu_update(path, coasting=True)
    L, q0 = ekf.platform.layout, ekf.platform.layout.sx("quat").start
    # the accelerometer (the side force and moment models) does not turn the heading
    for block in ("coef", "bias_w"):
        assert np.array_equal(ekf.x[L.sx(block)], x0[L.sx(block)]), block
    assert abs(_turn_about_down(ekf.x, x0, q0)) < 1e-12  # the heading is not turned
    assert np.max(np.abs(_roll_pitch(ekf.x, q0) - _roll_pitch(x0, q0))) > 1e-7  # roll/pitch are
    assert not np.array_equal(ekf.x[L.sx("bias_f")], x0[L.sx("bias_f")])  # not considered
    # the gyro, which measures the rate the attitude was integrated with, still may
    ekf, x0, _ = _imu_update(path, coasting=True, innovation=BOTH)
    assert abs(_turn_about_down(ekf.x, x0, q0)) > 1e-9
    assert np.array_equal(ekf.x[L.sx("bias_w")], x0[L.sx("bias_w")])
    # aided, the same update corrects all of them
    ekf, x0, _ = _imu_update(path, coasting=False, innovation=BOTH)
    assert not np.array_equal(ekf.x[L.sx("coef")], x0[L.sx("coef")])
    assert not np.array_equal(ekf.x[L.sx("bias_w")], x0[L.sx("bias_w")])
    assert abs(_turn_about_down(ekf.x, x0, q0)) > 1e-9


def test_default_updates_everything_while_coasting_but_coefficients() -> None:
    ekf, x0, _ = _imu_update("tp2", coasting=True, innovation=BOTH)
    L, q0 = ekf.platform.layout, ekf.platform.layout.sx("quat").start
    assert np.array_equal(ekf.x[L.sx("coef")], x0[L.sx("coef")])
    assert not np.array_equal(ekf.x[L.sx("bias_w")], x0[L.sx("bias_w")])
    assert abs(_turn_about_down(ekf.x, x0, q0)) > 1e-9


@pytest.mark.parametrize("policy", ["never", "aided"])
def test_covariance_is_the_joseph_form_of_the_gain_used(tmp_path: Path, policy: str) -> None:
    """P after the update equals (I - K'H) P (I - K'H)^T + K' R K'^T for the masked gain K'
    with its accelerometer columns projected (rebuilt in numpy), symmetric, positive definite."""
    path = _config(tmp_path, {"consider_gyro_bias": ON, "model_heading": policy})
    ekf, imu, u, z, R = _imu_setup(path, True, BOTH)
    pl = ekf.platform
    P0 = ekf.P.copy()
    y, H = np.zeros(6), np.zeros((6, pl.n_dx))
    imu.observe(ekf.x, u, z, y, H)
    Hc = H.copy()
    K = P0 @ Hc.T @ np.linalg.inv(Hc @ P0 @ Hc.T + R)
    K[ekf._mask_coast == 0.0, :] = 0.0
    a = pl.layout.sdx("att").start
    ekf._heading_projector()
    K[a : a + 3, :3] = ekf._proj @ K[a : a + 3, :3]  # the accelerometer columns only
    IKH = np.eye(pl.n_dx) - K @ Hc
    expect = IKH @ P0 @ IKH.T + K @ R @ K.T
    assert ekf.update(imu, z, R, u, y, H).accepted
    assert np.allclose(ekf.P, expect, rtol=1e-9, atol=1e-14)
    assert np.allclose(ekf.P, ekf.P.T) and np.min(np.linalg.eigvalsh(ekf.P)) > 0


def test_model_heading_must_be_a_known_policy(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="model_heading"):
        load_platform_config(_config(tmp_path, {"model_heading": "sometimes"}))
