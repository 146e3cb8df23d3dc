"""Delayed fusion keeps what was fused on arrival (``InsEkf.flush``).

A measurement older than half an IMU interval is fused by restoring a snapshot and replaying the
IMU from there; the measurements fused on arrival since that snapshot must be fused again in the
replay. Before, the dead-reckoning baseline (airspeed fused on arrival at every sample, so no
snapshot was taken) lost a whole outage of airspeed aiding at the first returning GNSS fix."""

from __future__ import annotations

import numpy as np

from vdm_estimator.giinav import _meas_kernels as mkern
from vdm_estimator.giinav.config import GiiNavConfig
from vdm_estimator.giinav.ekf import InsEkf

NS = 1_000_000_000
DT_NS = NS // 10  # a 10-Hz IMU
LLA = np.array([np.radians(46.5), np.radians(6.6), 600.0])
V_N = np.array([20.0, 0.0, 0.0])
WIND_N = np.array([0.0, 3.0, 0.0])


def _ekf() -> InsEkf:
    ekf = InsEkf(GiiNavConfig(wind_states=True))
    P0 = np.diag([1.0] * 3 + [0.3] * 3 + [0.02] * 3 + [0.05] * 3 + [1e-3] * 3 + [2.0] * 3) ** 2
    ekf.initialise(0, LLA, V_N, np.array([1.0, 0.0, 0.0, 0.0]), P0, w_n=np.zeros(3))
    return ekf


def _airspeed(ekf: InsEkf, t_ns: int) -> None:
    tas = float(np.linalg.norm(V_N - WIND_N))
    ekf.fuse("airspeed", t_ns, lambda x, n, dto: mkern.airspeed_k(x, n, tas, 0.5, 1.0))


def _gnss_vel(ekf: InsEkf, t_ns: int) -> None:
    sig, lever = np.full(3, 0.1), np.zeros(3)
    ekf.fuse("gnss_vel", t_ns, lambda x, n, dto: mkern.gnss_vel_k(x, n, V_N, sig, lever))


def _fly(delayed: bool) -> InsEkf:
    """30 s of level flight, airspeed fused on arrival after every IMU sample, one GNSS velocity
    stamped at sample 200: delivered on time (after that sample's airspeed) or one sample late."""
    ekf = _ekf()
    f_b, w_b = np.array([0.0, 0.0, -9.80665]), np.zeros(3)
    for k in range(1, 301):
        t = k * DT_NS
        ekf.predict(t, f_b, w_b)
        _airspeed(ekf, t)
        if k == 200 and not delayed:
            _gnss_vel(ekf, t)
        if k == 201 and delayed:
            _gnss_vel(ekf, 200 * DT_NS)
    ekf.flush()
    return ekf


def test_a_delayed_fix_keeps_the_measurements_fused_on_arrival() -> None:
    on_time, late = _fly(False), _fly(True)
    # the wind is learnt from the airspeed updates: it must survive the late fix's replay
    assert late.P[15, 15] < 0.5 * (2.0**2)
    np.testing.assert_allclose(late.P, on_time.P, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(late.x, on_time.x, rtol=0, atol=1e-9)
    assert late.stats["airspeed"].accepted == on_time.stats["airspeed"].accepted == 300
    assert late.stats["gnss_vel"].accepted == on_time.stats["gnss_vel"].accepted == 1


def test_buffers_stay_bounded_while_fusing_on_arrival() -> None:
    ekf = _fly(False)
    keep = (ekf.cfg.max_delay_s + 0.2) * NS / DT_NS + 2 * ekf.cfg.fold_every
    assert len(ekf._imu) <= keep and len(ekf._snaps) <= keep and len(ekf._fused) <= 2 * keep


def test_velocity_recovery_reopens_the_wind() -> None:
    # Given a dead-reckoning filter whose velocity and wind are both 10 m/s off to the east, and
    # confident of them (the airspeed and sideslip agree with that wrong pair), flying north
    ekf = _ekf()
    ekf.x[3:6] = V_N + [0.0, 10.0, 0.0]
    ekf.x[25:28] = [0.0, 10.0, 0.0]  # nominal wind (kernels' WIND index)
    ekf.P[3:6, 3:6] = np.eye(3) * 0.1**2
    ekf.P[15:18, 15:18] = np.eye(3) * 0.1**2
    f_b, w_b = np.array([0.0, 0.0, -9.80665]), np.zeros(3)
    sig, lever = np.full(3, 0.1), np.zeros(3)
    tas = float(np.linalg.norm(V_N))  # calm truth: the pitot reads the ground speed
    # When GNSS velocity (the truth) is refused until the recovery forces it in, the pitot and
    # sideslip fused all along
    for k in range(1, 151):
        t = k * DT_NS
        ekf.predict(t, f_b, w_b)
        ekf.fuse("airspeed", t, lambda x, n, dto: mkern.airspeed_k(x, n, tas, 0.5, 1.0))
        if k % 2 == 0:
            ekf.fuse("gnss_vel", t, lambda x, n, dto: mkern.gnss_vel_k(x, n, V_N, sig, lever))
    # Then the recovery happened and the velocity stayed where GNSS put it: the wind was
    # re-opened with it, so the airspeed updates moved the wind, not the velocity back
    assert ekf.stats["gnss_vel"].recovered >= 1
    assert abs(ekf.x[4] - V_N[1]) < 0.5
    assert abs(ekf.x[26]) < 1.0
