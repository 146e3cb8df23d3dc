"""Resource manager on the toy model: late, out-of-order, duplicate, too-old, missing data."""

from __future__ import annotations

import numpy as np

from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.manager import ResourceManager, StreamSpec
from vdm_estimator.core.ringbuffer import Push

from .toy import ToyPlatform, ToyPos, ToyReduced, ToyVel, reduce_toy

MS = 1_000_000
T0 = 1_000_000_000_000


def make(
    retention_s: float = 1.0, vel: StreamSpec | None = None, capacity: int = 256
) -> ResourceManager:
    """Toy filter at 100 Hz: position at 5 Hz, velocity as ``vel`` (default 10 Hz)."""
    ekf = EKF(ToyPlatform(), np.zeros(3), np.diag([4.0, 1.0, 0.01]))
    return ResourceManager(
        ekf,
        [(ToyPos(), StreamSpec(0.2, 0.35)), (ToyVel(), vel or StreamSpec(0.1, 0.05))],
        StreamSpec(0.05, 0.03),
        t0_ns=T0,
        period_s=0.01,
        retention_s=retention_s,
        capacity=capacity,
        u0=np.zeros(1),
    )


def data(n_s: float = 4.0) -> list[tuple[str, int, float]]:
    """Truth p = t^2/2 * 0.2 + 3 t, v = 3 + 0.2 t; vel sensor bias 0.1; commands at 20 Hz."""
    rng = np.random.default_rng(1)
    out: list[tuple[str, int, float]] = []
    for i in range(int(n_s / 0.05)):
        out.append(("cc", T0 + i * 50 * MS, 0.2))
    for i in range(1, int(n_s / 0.2)):
        t = i * 0.2
        out.append(("pos", T0 + i * 200 * MS, 3 * t + 0.1 * t * t + rng.normal(0, 0.5)))
    for i in range(1, int(n_s / 0.1)):
        t = i * 0.1
        out.append(("vel", T0 + i * 100 * MS, 3 + 0.2 * t + 0.1 + rng.normal(0, 0.1)))
    return out


def run(
    rm: ResourceManager,
    arrivals: list[tuple[int, str, int, float]],
    grid_ns: int = 1,
    finish: bool = True,
) -> dict[int, np.ndarray]:
    """Feed (arrival_ns, stream, t_ns, value) in arrival order, stepping to each arrival time
    (rounded down to a multiple of ``grid_ns`` after T0), then (``finish``) 1 s past the last
    arrival; record x per epoch (final)."""
    sol: dict[int, np.ndarray] = {}
    rm.on_epoch = lambda k, m, replay: sol.__setitem__(k, m.ekf.x.copy())
    for now, name, t, v in sorted(arrivals, key=lambda a: a[0]):
        if name == "cc":
            rm.push_command(t, np.array([v]))
        else:
            z, R = rm.streams[name].sensor.measurement(v)
            rm.push_measurement(name, t, z, R)
        rm.step(T0 + (now - T0) // grid_ns * grid_ns)
    if finish:
        rm.step(T0 + (arrivals[-1][0] + 10**9 - T0) // grid_ns * grid_ns)
    return sol


def test_late_out_of_order_gnss_and_commands_give_same_trajectory() -> None:
    # Given the same data fused on time, and with position and commands 100-300 ms late
    d = data()
    on_time = [(t, n, t, v) for n, t, v in d]
    rng = np.random.default_rng(7)
    late = [
        (t + (int(rng.uniform(100, 300)) * MS if n in ("pos", "cc") else 0), n, t, v)
        for n, t, v in d
    ]
    # When both are run
    a, b = make(), make()
    sa, sb = run(a, on_time), run(b, late)
    # Then every epoch's final estimate agrees, and back-propagation did happen
    assert b.n_rollbacks > 0 and b.stats()["pos"].late > 0 and b.stats()["cc"].late > 0
    common = sorted(set(sa) & set(sb))
    assert len(common) > 300
    err = max(abs(sa[k][0] - sb[k][0]) for k in common)
    assert err < 1e-9
    assert abs(a.ekf.x[2] - 0.1) < 0.05  # the bias is observable


def test_older_than_retention_is_dropped_and_counted() -> None:
    rm = make(retention_s=0.5)
    rm.step(T0 + 2000 * MS)
    z, R = np.array([1.0]), np.array([[0.25]])
    assert rm.push_measurement("pos", T0 + 1000 * MS, z, R) is Push.TOO_OLD
    assert rm.stats()["pos"].too_old == 1
    assert rm.push_measurement("pos", T0 + 1700 * MS, z, R) is not Push.TOO_OLD
    rm.step(T0 + 2000 * MS)
    assert rm.n_rollbacks == 1 and rm.n_replayed_epochs == 30


def test_duplicates_counted_and_fused_once() -> None:
    rm = make()
    z, R = np.array([0.5]), np.array([[0.25]])
    assert rm.push_measurement("pos", T0 + 200 * MS, z, R) is Push.OK
    assert rm.push_measurement("pos", T0 + 200 * MS, z, R) is Push.DUPLICATE
    rm.step(T0 + 300 * MS)
    st = rm.stats()["pos"]
    assert st.duplicate == 1 and st.accepted == 1


def test_missing_data_never_stalls() -> None:
    # Given a sensor that delivered once, then stops
    rm = make()
    rm.push_measurement("pos", T0 + 200 * MS, np.array([0.6]), np.array([[0.25]]))
    # When time advances past its waiting time
    rm.step(T0 + 400 * MS)
    assert rm.t_ns == T0 + 400 * MS - 0 or rm.t_ns < T0 + 400 * MS
    assert rm.t_ns <= T0 + 400 * MS
    rm.step(T0 + 5000 * MS)
    # Then the filter reached the present and counted the miss
    assert rm.t_ns == T0 + 5000 * MS
    assert rm.stats()["pos"].missed >= 1


def test_waits_for_due_sample_then_fuses_it_without_rollback() -> None:
    rm = make()
    z, R = np.array([0.0]), np.array([[0.25]])
    rm.push_measurement("pos", T0 + 200 * MS, z, R)
    rm.step(T0 + 300 * MS)
    # next pos due at 400 ms: the filter must stop before passing it while within 350 ms wait
    rm.step(T0 + 500 * MS)
    assert rm.t_ns < T0 + 400 * MS
    rm.push_measurement("pos", T0 + 400 * MS, z, R)
    rm.step(T0 + 500 * MS)
    assert rm.t_ns == T0 + 500 * MS and rm.n_rollbacks == 0
    assert rm.stats()["pos"].accepted == 2


def test_gate_rejects_outlier() -> None:
    rm = make()
    rm.push_measurement("pos", T0 + 200 * MS, np.array([1000.0]), np.array([[0.25]]))
    rm.step(T0 + 300 * MS)
    st = rm.stats()["pos"]
    assert st.rejected == 1 and st.accepted == 0
    assert abs(rm.ekf.x[0]) < 1e-9


def test_switch_platform_reduces_filter_and_history_without_jump() -> None:
    rm = make()
    d = data(2.0)
    run(rm, [(t, n, t, v) for n, t, v in d])
    x_before = rm.ekf.x.copy()
    n_rb = rm.n_rollbacks
    rm.switch_platform(ToyReduced(float(rm.ekf.x[2])), reduce_toy)
    assert rm.ekf.x.shape == (2,) and rm.ekf.P.shape == (2, 2)
    assert np.allclose(rm.ekf.x, x_before[:2])
    assert rm.history.n_dx == 2
    # a late sample after the switch back-propagates in the reduced layout
    rm.push_measurement("vel", rm.t_ns - 50 * MS, np.array([3.5]), np.array([[0.01]]))
    rm.step(rm.t_ns + 10 * MS)
    assert rm.n_rollbacks == n_rb + 1 and rm.ekf.x.shape == (2,)
