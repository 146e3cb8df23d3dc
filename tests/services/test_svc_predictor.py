"""The VDM service's low-latency output (services.vdm.predictor) and the hand-over by stamp.

The predictor must give, for an epoch the resource manager has not passed yet, the state the
manager reaches when the awaited GNSS sample never comes (same prediction, same IMU updates),
and must never disturb the manager."""

from __future__ import annotations

import numpy as np
import pytest

from services.vdm.handover import split_at_handover
from services.vdm.predictor import Predictor
from shared import keys
from shared.messages import Airspeed, ControlCommand, ImuSample
from vdm_estimator.bench import TruthInit
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.navigate import STREAMS
from vdm_estimator.platforms import load_platform


@pytest.fixture(scope="module")
def flight() -> SyntheticFlight:
    return simulate(load_platform(load_platform_config("tp2")), 4.0, seed=1, settle_s=5.0)


def build(fl: SyntheticFlight) -> ResourceManager:
    cfg = load_platform_config("tp2")
    return build_vdm(cfg, TruthInit(load_platform(cfg), fl, 0), fl.u[0], reduce_after_s=-1.0)


def feed(rm: ResourceManager, fl: SyntheticFlight, t_end: int, gnss: bool,
         pred: Predictor | None = None) -> None:  # fmt: skip
    """Push the flight's samples stamped <= t_end (GNSS only if ``gnss``), stepping at each."""
    for s, t, m in fl.messages:
        if t <= rm.t0_ns or t > t_end:
            continue
        if s == keys.CC:
            u = np.array(m.u)  # type: ignore[attr-defined]
            rm.push_command(t, u)
            if pred is not None:
                pred.add_command(t, u)
        elif s in STREAMS and (gnss or s == keys.IMU):
            z, R = rm.streams[STREAMS[s]].sensor.measurement(m)
            rm.push_measurement(STREAMS[s], t, z, R)
            if pred is not None:
                pred.add_measurement(STREAMS[s], t, z, R)
        rm.step(t)


def test_predicted_epochs_equal_the_managers_without_the_awaited_gnss(
    flight: SyntheticFlight,
) -> None:
    t_stop = int(flight.t_ns[150])  # 1.5 s in: GNSS due and awaited (wait_s 0.35 s)
    rm = build(flight)
    pred = Predictor(rm)
    feed(rm, flight, t_stop, gnss=True, pred=pred)
    # GNSS stops now: the manager waits for the due sample, the IMU goes on for 20 epochs
    last = rm.t0_ns
    for s, t, m in flight.messages:
        if s == keys.CC and t_stop < t <= t_stop + 200_000_000:
            pred.add_command(t, np.array(m.u))  # type: ignore[attr-defined]
            rm.push_command(t, np.array(m.u))  # type: ignore[attr-defined]
        elif s == keys.IMU and t_stop < t <= t_stop + 200_000_000:
            z, R = rm.streams["imu"].sensor.measurement(m)
            rm.push_measurement("imu", t, z, R)
            pred.add_measurement("imu", t, z, R)
            rm.step(t)
            last = t
    k_mgr = rm.k
    x_mgr = rm.ekf.x.copy()
    newest = (last - rm.t0_ns) // rm.period_ns
    assert newest - k_mgr >= 10, "the manager should be waiting for GNSS"
    got: dict[int, np.ndarray] = {}

    def on(j: int, ekf: EKF) -> None:
        got[j] = ekf.x.copy()

    assert pred.run(newest, on) == newest - k_mgr
    assert rm.k == k_mgr and np.array_equal(rm.ekf.x, x_mgr)  # manager untouched
    # the manager gives up waiting for the GNSS that never comes: same data, same epochs
    mine: dict[int, np.ndarray] = {}
    rm.on_epoch = lambda k, r, replay: mine.__setitem__(k, r.ekf.x.copy())
    rm.step(last + 400_000_000 - 10_000_000)  # past the wait, not past the last IMU epoch + 1
    for j in range(k_mgr + 1, newest + 1):
        assert np.array_equal(got[j], mine[j]), j  # bitwise: same arithmetic on the same data
    # re-seeded after the manager moved: nothing left to predict
    assert pred.run(newest) == 0


def test_handover_by_stamp_not_arrival() -> None:
    t0 = 1_000_000_000
    imu = [ImuSample(t0 + i * 10_000_000, "t", (0.0, 0.0, -9.8), (0.01 * i, 0.0, 0.0), 0.01)
           for i in range(5)]  # fmt: skip
    cc_early = ControlCommand(t0 + 18_000_000, "t", (0.5, 0.0, 0.0, 0.0))
    cc_late_arrival = ControlCommand(t0 + 28_000_000, "t", (0.6, 0.0, 0.0, 0.0))
    cc_after = ControlCommand(t0 + 38_000_000, "t", (0.7, 0.0, 0.0, 0.0))
    air_same = Airspeed(t0 + 30_000_000, "t", 25.0, 0.5)
    air_before = Airspeed(t0 + 20_000_000, "t", 24.0, 0.5)
    items = [(keys.IMU, imu[0]), (keys.IMU, imu[1]), (keys.CC, cc_early), (keys.IMU, imu[2]),
             (keys.AIRSPEED, air_before), (keys.IMU, imu[3]), (keys.AIRSPEED, air_same),
             (keys.CC, cc_late_arrival), (keys.IMU, imu[4]), (keys.CC, cc_after)]  # fmt: skip
    ho = split_at_handover(items, imu[3].t_ns)
    assert ho.u0 is not None and ho.u0[0] == 0.6  # stamped 28 ms <= 30 ms, arrived after the cut
    assert ho.omega_b is not None and ho.omega_b[0] == pytest.approx(0.03)
    assert ho.tas == 24.0  # the airspeed of the same stamp comes after the IMU offline
    assert [m for _, m in ho.after] == [air_same, cc_late_arrival, imu[4], cc_after]
