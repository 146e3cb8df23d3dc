"""Load shedding in the resource manager (``ResourceManager.span``, core/manager.py module doc):
whole epochs are skipped, never the fast stream's sample of an epoch that is predicted, no slow
(GNSS-like) sample is lost, and back-propagation stays exact over the shed grid."""

from __future__ import annotations

import numpy as np

from vdm_estimator.core.manager import ResourceManager, StreamSpec

from .test_manager import T0
from .test_manager import make as make_toy
from .test_manager import run as run_arrivals

MS = 1_000_000
SPAN = 4
POS_OFFSET_MS = 10  # position fixes fall in the epoch after a run epoch: always a skipped one


def make() -> ResourceManager:
    """The toy filter with velocity at 100 Hz (the fast, IMU-like stream; position at 5 Hz is
    slower than the span)."""
    return make_toy(vel=StreamSpec(0.01, 0.0), capacity=1024)


def data(n_s: float = 4.0) -> list[tuple[str, int, float]]:
    """Truth p = 3 t + 0.1 t^2, v = 3 + 0.2 t; velocity bias 0.1; commands at 20 Hz."""
    rng = np.random.default_rng(2)
    out: list[tuple[str, int, float]] = [
        ("cc", T0 + i * 50 * MS, 0.2) for i in range(int(n_s / 0.05))
    ]
    for i in range(1, int(n_s / 0.2)):
        t_ns = T0 + (i * 200 + POS_OFFSET_MS) * MS
        t = (t_ns - T0) * 1e-9
        out.append(("pos", t_ns, 3 * t + 0.1 * t * t + rng.normal(0, 0.5)))
    for i in range(1, int(n_s / 0.01)):
        t = i * 0.01
        out.append(("vel", T0 + i * 10 * MS, 3 + 0.2 * t + 0.1 + rng.normal(0, 0.1)))
    return out


def run(
    rm: ResourceManager, arrivals: list[tuple[int, str, int, float]], span: int, **kw: bool
) -> dict[int, np.ndarray]:
    """:func:`test_manager.run` with the filter's span set, stepping on a clock rounded to
    whole spans (so every run has the same grid)."""
    rm.span = span
    return run_arrivals(rm, arrivals, span * rm.period_ns, **kw)


def test_span_skips_whole_epochs_and_keeps_every_slow_sample() -> None:
    # Given a flight fed on time to a filter told to run every SPAN-th epoch
    d = data()
    rm = make()
    sol = run(rm, [(t, n, t, v) for n, t, v in d], SPAN)
    # Then only every SPAN-th epoch ran (one prediction over SPAN periods each) ...
    ks = sorted(sol)
    assert len(ks) > 50 and set(np.diff(ks)) == {SPAN}
    assert rm.n_shed_epochs == (SPAN - 1) * len(ks)
    assert all(rm.span_of(k) == SPAN for k in ks[-10:])
    # ... the fast stream's samples of the skipped epochs were dropped whole and counted, those
    # of the run epochs fused ...
    st = rm.stats()
    t_vel = [t for n, t, _ in d if n == "vel"]
    n_run = sum(1 for k in ks if T0 + k * rm.period_ns <= t_vel[-1])  # (then 1 s without data)
    assert st["vel"].accepted + st["vel"].rejected == n_run
    assert st["vel"].shed == len(t_vel) - n_run
    # ... every position fix (all in skipped epochs) was fused at the run epoch covering it ...
    n_pos = sum(1 for n, _, _ in d if n == "pos")
    assert st["pos"].accepted == n_pos and st["pos"].shed == 0
    # ... and the estimate still follows the truth (and the observable velocity bias)
    t = (rm.t_ns - T0) * 1e-9
    assert abs(rm.ekf.x[0] - (3 * t + 0.1 * t * t)) < 0.5
    assert abs(rm.ekf.x[2] - 0.1) < 0.05


def test_back_propagation_over_a_shed_grid_is_exact() -> None:
    # Given the same data on time, and with the fixes and the commands 100-300 ms late
    d = data()
    rng = np.random.default_rng(5)
    late = [
        (t + (int(rng.uniform(100, 300)) * MS if n in ("pos", "cc") else 0), n, t, v)
        for n, t, v in d
    ]
    a, b = make(), make()
    sa = run(a, [(t, n, t, v) for n, t, v in d], SPAN)
    sb = run(b, late, SPAN)
    # Then late samples (of skipped epochs too) were back-propagated over the same grid, and
    # every epoch's final estimate agrees with the on-time run
    assert b.n_rollbacks > 0 and b.stats()["cc"].late > 0
    assert set(sb) - set(sa) == {0}  # (a command late for the first prediction re-ran epoch 0)
    err = max(float(np.abs(sa[k] - sb[k]).max()) for k in sa)
    assert err < 1e-9


def test_back_to_span_one_runs_every_epoch_again() -> None:
    # Given a filter shedding for the first 2 s, then told to run every epoch again
    d = sorted(((t, n, t, v) for n, t, v in data()), key=lambda a: a[0])
    rm = make()
    half = [a for a in d if a[0] < T0 + 2_000 * MS]
    run(rm, half, SPAN, finish=False)
    k_switch = rm.k
    sol = run(rm, d[len(half) :], 1)
    # Then every epoch after the switch ran, with its own fast sample, and none was shed
    assert sorted(sol) == list(range(k_switch + 1, rm.k + 1))
    assert all(rm.span_of(k) == 1 for k in sol)
    shed = rm.stats()["vel"].shed
    assert 0 < shed < 200 + SPAN  # only the first 2 s shed: 3 of 4 of 200 samples
