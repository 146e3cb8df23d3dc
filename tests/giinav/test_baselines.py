"""Baselines: inertial coasting against an analytic error budget; wind-relative dead reckoning."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared import earth
from vdm_estimator.giinav import GiiNavConfig, ImuNoise
from vdm_estimator.giinav.baselines import (
    RunResult,
    ins_coasting,
    run_events,
    wind_dead_reckoning,
)
from vdm_estimator.giinav.testing import SensorSim, Truth, sensor_events

from .helpers import LEVER, WIND, Record, horiz, run_flight

OUT = (150.0, 270.0)  # 2-minute GNSS outage [s from start]
IMU = ImuNoise.low_cost_mems()
CFG = GiiNavConfig(imu=IMU, lever_gnss=tuple(LEVER))
SIM = SensorSim(seed=21)


@pytest.fixture(scope="module")
def ins_run(truth_wind: Truth) -> Record:
    return run_flight(truth_wind, IMU, SIM, CFG, outages=[OUT])


def _budget(P: np.ndarray, t: float) -> float:
    """1-sigma horizontal position error per axis after coasting t seconds from covariance P:
    sigma_p + sigma_v t + b_a t^2/2 + g dtheta t^2/2 + g b_g t^3/6 (attitude/bias sigmas)."""
    sd = np.sqrt(np.diag(P))
    g = 9.81
    return float(
        sd[0] + sd[3] * t + 0.5 * sd[9] * t**2 + 0.5 * g * sd[6] * t**2 + g * sd[12] * t**3 / 6.0
    )


def test_ins_coasting_drift_matches_analytic_budget(ins_run: Record) -> None:
    r = ins_run
    i0 = int(np.searchsorted(r.t, OUT[0]))
    i1 = int(np.searchsorted(r.t, OUT[1])) - 1
    T = r.t[i1] - r.t[i0]
    budget = _budget(r.P[i0], T)
    sig_end = math.sqrt(0.5 * (r.P[i1][0, 0] + r.P[i1][1, 1]))
    err_end = float(horiz(r.pos_err[i1 : i1 + 1])[0])
    # The drift is real (more than GNSS noise) and inside the budget (3 sigma, 2 axes)
    assert err_end > 2.0
    assert err_end < 3.0 * math.sqrt(2.0) * budget
    # The filter's own coasting sigma agrees with the analytic budget within a factor of 3
    assert budget / 3.0 < sig_end < 3.0 * budget, (budget, sig_end)
    # and the filter recovers once GNSS is back
    assert horiz(r.pos_err[r.t > OUT[1] + 20.0]).max() < 1.5


def _outage_error(res: RunResult, truth: Truth, t_s: float) -> float:
    k = int(np.searchsorted((res.t_ns - truth.t_ns[0]) * 1e-9, t_s))
    j = int(np.searchsorted(truth.t_ns, res.t_ns[k]))
    return float(np.hypot(*earth.lla_to_ned(truth.lla[j], res.lla[k])[0:2]))


def test_wind_dead_reckoning_beats_inertial_coasting(truth_wind: Truth) -> None:
    # Given the same events for both baselines and a 2-minute outage in 5 m/s wind
    ev, _, _ = sensor_events(truth_wind, IMU, SIM)
    t0 = int(truth_wind.t_ns[0])
    outs = [(t0 + int(OUT[0] * 1e9), t0 + int(OUT[1] * 1e9))]
    ins_nav, dr_nav = ins_coasting(CFG), wind_dead_reckoning(CFG)
    ins = run_events(ins_nav, ev, outs)
    dr = run_events(dr_nav, ev, outs)
    # Then the wind was estimated before the outage
    w = dr_nav.solution().wind_n
    assert w is not None and np.linalg.norm(w[0:2] - np.array(WIND[0:2])) < 0.7
    assert dr_nav.stats["airspeed"].accepted > 2000
    # and dead reckoning drifts much less than the INS by the end of the outage
    e_ins = _outage_error(ins, truth_wind, OUT[1] - 1.0)
    e_dr = _outage_error(dr, truth_wind, OUT[1] - 1.0)
    assert e_dr < 40.0
    assert e_dr < 0.6 * e_ins, (e_dr, e_ins)
    # and the dead-reckoning covariance covers its error (3 sigma per horizontal axis)
    k = int(np.searchsorted((dr.t_ns - truth_wind.t_ns[0]) * 1e-9, OUT[1] - 1.0))
    assert e_dr < 3.0 * float(np.hypot(*dr.pos_sigma[k, 0:2]))
    assert ins_nav.suppressed > 0 and dr_nav.suppressed == ins_nav.suppressed


def test_batch_and_sample_wise_replay_agree(truth_wind: Truth) -> None:
    ev, _, _ = sensor_events(truth_wind, IMU, SIM)
    ev = ev[:8000]
    a = run_events(ins_coasting(CFG), ev, batch=True)
    b = run_events(ins_coasting(CFG), ev, batch=False)
    assert np.array_equal(a.t_ns, b.t_ns)
    assert np.allclose(a.lla, b.lla, rtol=0, atol=1e-12, equal_nan=True)
    assert a.aligned.any()
