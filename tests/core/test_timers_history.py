import numpy as np
import pytest

from vdm_estimator.core.history import StateHistory
from vdm_estimator.core.timers import SensorTimer


def test_timer_waits_only_within_waiting_time() -> None:
    tm = SensorTimer("gnss", period_ns=200, wait_ns=300)
    assert not tm.must_wait(10_000, now_ns=0)  # nothing expected before the first sample
    tm.on_sample(1000)
    assert tm.expected_ns() == 1200
    assert not tm.must_wait(1200, now_ns=1250)  # due time not before the epoch boundary
    assert tm.must_wait(1201, now_ns=1250)
    assert tm.must_wait(1201, now_ns=1499)
    assert not tm.must_wait(1201, now_ns=1500)  # waited long enough: proceed
    assert tm.stats.missed == 1
    assert not tm.must_wait(1201, now_ns=1600)
    assert tm.stats.missed == 1  # one miss per due time
    tm.on_sample(900)  # late, older sample does not move the expectation back
    assert tm.expected_ns() == 1200


def test_timer_rejects_bad_settings() -> None:
    with pytest.raises(ValueError, match="gnss"):
        SensorTimer("gnss", period_ns=0, wait_ns=0)


def test_history_bounded_and_restores() -> None:
    h = StateHistory(4, 2, 2)
    for k in range(10):
        h.save(k, np.full(2, float(k)), np.eye(2) * k)
    assert (h.k_min, h.k_max) == (6, 9)
    assert not h.has(5) and h.has(6)
    x, P = np.zeros(2), np.zeros((2, 2))
    h.restore(7, x, P)
    assert x[0] == 7.0 and P[1, 1] == 7.0
    assert not h.has(8)  # later epochs forgotten after a restore
    with pytest.raises(KeyError, match="epoch 3"):
        h.restore(3, x, P)
    n0 = h.nbytes()
    h.rebuild(1, 1, lambda x, P: (x[:1], P[:1, :1]))
    assert h.nbytes() < n0
    h.restore(6, x[:1], P[:1, :1])
    assert x[0] == 6.0


def test_history_returns_the_aux_saved_with_an_epoch_and_keeps_it_through_rebuild() -> None:
    h = StateHistory(4, 2, 2)
    for k in range(6):
        h.save(k, np.zeros(2), np.eye(2), aux=("k", k))
    x, P = np.zeros(2), np.zeros((2, 2))
    assert h.restore(4, x, P) == ("k", 4)
    h.rebuild(1, 1, lambda x, P: (x[:1], P[:1, :1]))
    assert h.restore(3, x[:1], P[:1, :1]) == ("k", 3)
    h.save(4, np.zeros(1), np.eye(1))
    assert h.restore(4, x[:1], P[:1, :1]) is None
