"""Physical sanity of the truth run: trim, energy, strapdown consistency, lever arm, servos."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared import earth
from shared.rotations import quat_exp, quat_mult, quat_normalize, quat_to_dcm
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.config import load_truth, perturb
from vdm_estimator.sim.dynamics import derivative
from vdm_estimator.sim.runner import SimRun, SimSettings, simulate
from vdm_estimator.sim.sensors import imu_truth
from vdm_estimator.sim.truth_model import prop_thrust_torque


@pytest.mark.parametrize("name", ["calm", "calm_delta"])
def test_trim_holds_height_and_airspeed(name: str) -> None:
    # Given a trimmed start in still air, when flying straight for 60 s
    run = simulate(name, SimSettings(seed=1))
    h = run.store[:, L.ST_X + 2]
    V = run.store[:, L.ST_VA]
    # Then height and airspeed stay at the trim values
    assert np.max(np.abs(h - run.h0)) < 0.5
    assert np.max(np.abs(V - run.model.airspeed)) < 0.2
    assert run.store[-1, L.ST_T] == pytest.approx(60.0)


def test_energy_rate_equals_specific_force_power(short_run: SimRun) -> None:
    # d/dt (|v|^2/2 - int g dh) = v . R_nb f_b (Coriolis and transport terms do no work)
    s = short_run.store
    x = s[:, L.ST_X : L.ST_X + L.NX]
    v = x[:, L.X_V : L.X_V + 3]
    R = np.stack([quat_to_dcm(q) for q in x[:, L.X_Q : L.X_Q + 4]])
    power = np.einsum("ni,nij,nj->n", v, R, s[:, L.ST_FB : L.ST_FB + 3])
    g = np.array([earth.normal_gravity(a, b) for a, b in x[:, [0, 2]]])
    dt = short_run.dt_store
    e_kin = 0.5 * np.sum(v**2, axis=1)
    e_pot = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(x[:, 2]))])
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * dt)])
    energy = e_kin + e_pot - (e_kin[0] + e_pot[0])
    assert np.max(np.abs(energy - work)) < 0.02 * np.max(np.abs(work)) + 1.0
    assert np.max(np.abs(work)) > 50.0  # the flight does exchange energy (climb, speed changes)


@pytest.mark.parametrize("seed", range(5))
def test_windmilling_propeller_gives_no_thrust(seed: int) -> None:
    m = perturb(load_truth("tp2"), 0.45, seed)
    for n in (5.0, 20.0, 60.0):
        for V in np.linspace(5.0, 120.0, 40):
            T, Q = prop_thrust_torque(n, V, 1.2, m.P)
            assert not (Q <= 0.0 and T > 0.0), (n, V, T, Q)


def _strapdown(run: SimRun, i0: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the error-free IMU (at the IMU point) from the truth at row i0."""
    f, w = imu_truth(run.store, run.dt_store)
    dt = run.dt_store
    x0 = run.store[i0, L.ST_X : L.ST_X + L.NX]
    r, v, q = x0[0:3].copy(), x0[L.X_V : L.X_V + 3].copy(), x0[L.X_Q : L.X_Q + 4].copy()
    for k in range(i0, i0 + n):  # sample k covers rows k -> k+1
        lat, h = r[0], r[2]
        w_ie = earth.omega_ie_n(lat)
        w_en = earth.omega_en_n(lat, h, v)
        q_mid = quat_mult(q, quat_exp(0.5 * dt * w[k]))
        acc = quat_to_dcm(q_mid) @ f[k] + earth.gravity_n(lat, h) - np.cross(w_en + 2 * w_ie, v)
        v_new = v + acc * dt
        v_mid = 0.5 * (v + v_new)
        m_r, n_r = earth.radii(lat)
        r = r + dt * np.array([v_mid[0] / (m_r + h), v_mid[1] / ((n_r + h) * math.cos(lat)),
                               -v_mid[2]])  # fmt: skip
        q_rot = quat_exp(-(quat_to_dcm(q).T @ (w_ie + w_en)) * dt)
        q = quat_normalize(quat_mult(quat_mult(q, quat_exp(w[k] * dt)), q_rot))
        v = v_new
    return r, v, q


def test_perfect_imu_integrates_to_the_truth(short_run: SimRun) -> None:
    # Given the IMU at its lever arm, when integrating the error-free samples over 5 s of a
    # manoeuvring part of the flight (orbit with climb), then the IMU point follows the truth.
    run = short_run
    i0, n = int(20.0 / run.dt_store), int(5.0 / run.dt_store)
    r, v, q = _strapdown_from_imu_point(run, i0, n)
    x1 = run.store[i0 + n, L.ST_X : L.ST_X + L.NX]
    r_true, v_true = _imu_point(run, x1)
    ned = earth.lla_to_ned(r, r_true)
    assert np.linalg.norm(ned) < 0.3
    assert np.linalg.norm(v - v_true) < 0.1
    dq = quat_mult(np.array([q[0], -q[1], -q[2], -q[3]]), x1[L.X_Q : L.X_Q + 4])
    assert 2.0 * np.linalg.norm(quat_normalize(dq)[1:]) < math.radians(0.05)


def _imu_point(run: SimRun, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    R = quat_to_dcm(x[L.X_Q : L.X_Q + 4])
    r_n = R @ run.model.r_bI
    lat, h = x[0], x[2]
    m_r, n_r = earth.radii(lat)
    lla = x[0:3] + np.array([r_n[0] / (m_r + h), r_n[1] / ((n_r + h) * math.cos(lat)), -r_n[2]])
    w_nb = x[L.X_W : L.X_W + 3] - R.T @ earth.omega_ie_n(lat)
    return lla, x[L.X_V : L.X_V + 3] + R @ np.cross(w_nb, run.model.r_bI)


def _strapdown_from_imu_point(run: SimRun, i0: int, n: int) -> tuple[np.ndarray, ...]:
    x0 = run.store[i0, L.ST_X : L.ST_X + L.NX].copy()
    lla, v = _imu_point(run, x0)
    store = run.store.copy()
    store[i0, L.ST_X : L.ST_X + 3] = lla
    store[i0, L.ST_X + L.X_V : L.ST_X + L.X_V + 3] = v
    shifted = SimRun(**{**run.__dict__, "store": store})
    return _strapdown(shifted, i0, n)


def test_imu_lever_arm_terms(short_run: SimRun) -> None:
    # The IMU specific force differs from the CoM one by dOmega r + Omega Omega r (eq. (17)).
    run = short_run
    row = run.store[int(30.0 / run.dt_store)]
    x = row[L.ST_X : L.ST_X + L.NX].copy()
    x[L.X_W : L.X_W + 3] += np.array([0.5, -0.3, 0.4])  # make the rate terms large
    u, wind = row[L.ST_U : L.ST_U + 4], row[L.ST_WIND : L.ST_WIND + 3]
    P0 = run.model.P.copy()
    P0[L.RIX : L.RIZ + 1] = 0.0
    r = np.array([0.3, -0.2, 0.1])
    P1 = P0.copy()
    P1[L.RIX : L.RIZ + 1] = r
    xd0, xd1, aux = np.zeros(L.NX), np.zeros(L.NX), np.zeros(12)
    derivative(x, u, wind, P0, xd0, aux)
    derivative(x, u, wind, P1, xd1, aux)
    w, wd = x[L.X_W : L.X_W + 3], aux[0:3]
    expected = np.cross(wd, r) + np.cross(w, np.cross(w, r))
    got = xd1[L.X_SF : L.X_SF + 3] - xd0[L.X_SF : L.X_SF + 3]
    assert np.linalg.norm(expected) > 0.05
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(xd0[L.X_SF : L.X_SF + 3], aux[3:6], rtol=1e-12)


def test_servo_rate_and_deflection_limits(short_run: SimRun) -> None:
    m = short_run.model
    a = short_run.store[:, L.ST_X + L.X_A + 1 : L.ST_X + L.X_A + 4]
    rate = np.abs(np.diff(a, axis=0)) / short_run.dt_store
    assert np.max(rate) <= m.param("rate_servo") * 1.001
    assert np.max(np.abs(a)) <= m.param("defl_max") + 0.02
    assert np.max(rate) > 0.5 * m.param("rate_servo")  # doublets hit the rate limit
