"""INS/GNSS EKF: accuracy at GNSS-noise level, NEES consistency, delayed fusion, gating."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.stats import chi2

from vdm_estimator.giinav import GiiNav, GiiNavConfig, ImuNoise
from vdm_estimator.giinav.testing import SensorSim, Truth

from .helpers import LEVER, Record, horiz, run_flight

SIM = SensorSim(gnss_pos_sigma=(1.0, 1.0, 2.0), gnss_vel_sigma=0.05, seed=11)


@pytest.fixture(scope="module")
def mems_runs(truth_wind: Truth) -> dict[float, Record]:
    imu = ImuNoise.low_cost_mems()
    cfg = GiiNavConfig(imu=imu, lever_gnss=tuple(LEVER))
    return {
        lat: run_flight(truth_wind, imu, dataclasses.replace(SIM, gnss_latency_s=lat), cfg)
        for lat in (0.0, 0.1, 0.3)
    }


def test_position_error_at_or_below_gnss_noise(mems_runs: dict[float, Record]) -> None:
    r = mems_runs[0.0]
    m = r.t > 30.0
    assert np.sqrt(np.mean(horiz(r.pos_err[m]) ** 2)) < 1.0  # GNSS horizontal sigma 1 m
    assert np.sqrt(np.mean(r.pos_err[m, 2] ** 2)) < 2.0
    assert np.max(np.linalg.norm(r.vel_err[m], axis=1)) < 0.2
    s = r.nav.stats
    assert s["gnss_pos"].accepted > 2900 and s["gnss_pos"].rejected < 5


def test_nees_within_chi_square_bounds(mems_runs: dict[float, Record]) -> None:
    # Given a converged filter (after 60 s), NEES of position, velocity and attitude (dof 3)
    r = mems_runs[0.0]
    nees = r.nees[r.t > 60.0]
    lo, hi = chi2.ppf(0.005, 3), chi2.ppf(0.995, 3)
    mean = nees.mean(axis=0)
    # Then the time-averaged NEES is near 3 and 99 % bounds hold for >= 95 % of epochs
    assert np.all(mean > 1.5) and np.all(mean < 5.0), mean
    inside = ((nees > lo) & (nees < hi)).mean(axis=0)
    assert np.all(inside > 0.9), inside


def test_yaw_and_biases_become_observable(mems_runs: dict[float, Record]) -> None:
    r = mems_runs[0.0]
    assert np.degrees(np.abs(r.att_err[r.t > 100.0]).max()) < 1.0
    sig = np.sqrt(np.diag(r.P[-1]))
    assert sig[12:15].max() < 0.2 * ImuNoise.low_cost_mems().gyro_bias_init_sigma


@pytest.mark.parametrize("latency", [0.1, 0.3])
def test_late_gnss_gives_same_trajectory(mems_runs: dict[float, Record], latency: float) -> None:
    # Given the same GNSS samples delivered on time or `latency` s late
    on, late = mems_runs[0.0], mems_runs[latency]
    # Then the estimated trajectories agree within 1 m (and nothing was discarded as too old)
    assert np.abs(on.pos_err - late.pos_err).max() < 1.0
    assert late.nav.stats["gnss_pos"].too_old == 0
    assert late.nav.stats["gnss_pos"].accepted == on.nav.stats["gnss_pos"].accepted


def _short_nav(truth: Truth) -> GiiNav:
    nav = GiiNav(GiiNavConfig(lever_gnss=tuple(LEVER)))
    nav.initialise(int(truth.t_ns[0]), truth.lla[0], truth.v_n[0], truth.q_nb[0])
    for k in range(300):
        nav.process_imu(int(truth.t_ns[k + 1]), truth.f_b[k], truth.omega_b[k])
    return nav


def test_outlier_is_gated_and_counted(truth_wind: Truth) -> None:
    nav = _short_nav(truth_wind)
    j = int(np.searchsorted(truth_wind.gnss_idx, 300))
    k = truth_wind.gnss_idx[j]
    before = nav.solution().lla.copy()
    bad = truth_wind.gnss_lla[j] + np.array([1e-5, 0.0, 0.0])  # ~64 m north
    assert not nav.process_gnss_pos(int(truth_wind.t_ns[k]), bad, np.ones(3))
    assert nav.stats["gnss_pos"].rejected == 1
    assert np.array_equal(nav.solution().lla, before)
    # a second fix with the same stamp is a duplicate (dropped); 1 ns later it is another fix
    assert not nav.process_gnss_pos(int(truth_wind.t_ns[k]), truth_wind.gnss_lla[j], np.ones(3))
    assert nav.duplicates == 1
    assert nav.process_gnss_pos(int(truth_wind.t_ns[k]) + 1, truth_wind.gnss_lla[j], np.ones(3))
    assert nav.stats["gnss_pos"].accepted == 1


def test_duplicated_fixes_are_fused_once(truth_wind: Truth) -> None:
    """The same GNSS fix delivered 1000 times is fused once: the position sigma is that of
    one fix (before the deduplication, 0.12 -> 0.05 m: overconfident)."""
    once, many = _short_nav(truth_wind), _short_nav(truth_wind)
    j = int(np.searchsorted(truth_wind.gnss_idx, 300))
    t = int(truth_wind.t_ns[truth_wind.gnss_idx[j]])
    once.process_gnss_pos(t, truth_wind.gnss_lla[j], np.ones(3))
    for _ in range(1000):
        many.process_gnss_pos(t, truth_wind.gnss_lla[j], np.ones(3))
    assert many.duplicates == 999 and many.stats["gnss_pos"].accepted == 1
    assert np.array_equal(once.solution().covariance, many.solution().covariance)


def test_too_old_measurement_is_counted(truth_wind: Truth) -> None:
    nav = _short_nav(truth_wind)
    assert not nav.process_gnss_pos(int(truth_wind.t_ns[10]), truth_wind.lla[10], np.ones(3))
    assert nav.stats["gnss_pos"].too_old == 1


def test_covariance_stays_symmetric_positive_definite(mems_runs: dict[float, Record]) -> None:
    for P in mems_runs[0.3].P[::20]:
        assert np.allclose(P, P.T, atol=1e-12)
        assert np.linalg.eigvalsh(P).min() > 0.0


def test_bad_input_names_the_problem(truth_wind: Truth) -> None:
    nav = _short_nav(truth_wind)
    t = int(truth_wind.t_ns[301])
    with pytest.raises(ValueError, match="3-vectors"):
        nav.process_imu(t, np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        nav.process_imu(t, np.array([0.0, np.nan, 0.0]), np.zeros(3))
    with pytest.raises(ValueError, match="not after"):
        nav.process_imu(int(truth_wind.t_ns[5]), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="process_gnss_pos lla"):
        nav.process_gnss_pos(t, np.array([0.1, np.inf, 3.0]), np.ones(3))
    with pytest.raises(ValueError, match="gate_prob"):
        GiiNavConfig(gate_prob=1.5)
