"""The offline runner's epoch recorder (``navigate._Recorder``): rows by epoch, overwritten by
re-propagation, a smaller layout clears the old tail, blocks grow as needed."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from vdm_estimator import navigate
from vdm_estimator.navigate import N_PAD_DX, N_PAD_X, _Recorder


def _rm(t_ns: int, n: int, value: float, period_ns: int = 100) -> Any:
    ekf = SimpleNamespace(
        x=np.full(n, value), P=np.diag(np.full(n - 1, 2.0 * value)), coasting=False
    )
    streams = {"imu": SimpleNamespace(nis=10.0 * value)}  # NIS of the epoch's IMU update
    return SimpleNamespace(ekf=ekf, t_ns=t_ns, t0_ns=0, period_ns=period_ns, health_status=None,
                           streams=streams)  # fmt: skip


def _arrays(rec: _Recorder) -> tuple[Any, Any, Any, Any]:
    x, pd, cols = rec.arrays()
    return x, pd, cols[:, 0], cols[:, 1]


def test_rows_in_epoch_order_replays_overwrite_and_shrink_clears_tail() -> None:
    # Given epochs 1..5 recorded in the 6-state layout, then epochs 3..5 replayed in 4 states
    rec = _Recorder()
    for k in range(1, 6):
        rec.on_epoch(k, _rm(100 * k, 6, float(k)), False)
    for k in (3, 4, 5):
        rec.on_epoch(k, _rm(100 * k, 4, -float(k)), True)
    x, pd, t_ns, n_state = _arrays(rec)
    # Then there is one row per epoch, in order, holding the last recording
    assert t_ns.tolist() == [100, 200, 300, 400, 500]
    assert n_state.tolist() == [6, 6, 4, 4, 4]
    assert x.shape == (5, N_PAD_X) and pd.shape == (5, N_PAD_DX)
    assert np.all(x[1, :6] == 2.0) and np.all(np.isnan(x[1, 6:]))
    assert np.all(pd[1, :5] == 4.0) and np.all(np.isnan(pd[1, 5:]))
    nis = rec.nis()  # the IMU column holds the last recording; streams absent are NaN
    imu = navigate.NIS_STREAMS.index("imu")
    assert nis[:, imu].tolist() == [10.0, 20.0, -30.0, -40.0, -50.0]
    assert np.isnan(np.delete(nis, imu, axis=1)).all()
    assert np.all(x[2, :4] == -3.0) and np.all(np.isnan(x[2, 4:]))  # old tail cleared
    assert np.all(pd[2, :3] == -6.0) and np.all(np.isnan(pd[2, 3:]))


def test_blocks_grow_and_unrecorded_epochs_are_skipped(monkeypatch: Any) -> None:
    # Given small blocks and epochs recorded sparsely across several blocks
    monkeypatch.setattr(navigate, "_BLOCK", 4)
    rec = _Recorder()
    for k in (2, 9, 10, 17):
        rec.on_epoch(k, _rm(k, 3, float(k), period_ns=1), False)
    x, _, t_ns, n_state = _arrays(rec)
    # Then only the recorded epochs come out, in epoch order
    assert t_ns.tolist() == [2, 9, 10, 17]
    assert n_state.tolist() == [3, 3, 3, 3]
    assert x[:, 0].tolist() == [2.0, 9.0, 10.0, 17.0]
    assert len(rec.blocks) == 5  # rows indexed by time from the first filter's epoch 0


def test_a_new_filter_after_a_reset_continues_the_epoch_index() -> None:
    # Given epochs of a first filter, then a reset filter whose epoch 0 is later in time
    rec = _Recorder()
    for k in range(1, 4):
        rec.on_epoch(k, _rm(100 * k, 5, 1.0), False)
    for k in range(0, 3):
        rec.on_epoch(k, _rm(500 + 100 * k, 5, 2.0), False)
    x, _, t_ns, _ = _arrays(rec)
    # Then the rows follow the time, not the filter's own epoch numbers
    assert t_ns.tolist() == [100, 200, 300, 500, 600, 700]
    assert x[:, 0].tolist() == [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]


def test_empty_recorder() -> None:
    x, pd, t_ns, n_state = _arrays(_Recorder())
    assert x.shape == (0, N_PAD_X) and pd.shape == (0, N_PAD_DX) and t_ns.size == n_state.size == 0
