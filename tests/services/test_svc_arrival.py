"""The VDM service's waiting times follow the measured lateness of a stream (services.vdm.arrival)
and waiting changes no result of the resource manager, only what it recomputes."""

from __future__ import annotations

import numpy as np
import pytest

from services.vdm.arrival import EVERY, MARGIN, MAX_WAIT_NS, WINDOW, ArrivalLatency
from shared import keys
from vdm_estimator.bench import TruthInit
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.navigate import STREAMS
from vdm_estimator.platforms import load_platform

MS = 1_000_000


def test_wait_follows_the_p99_lateness_within_bounds() -> None:
    a = ArrivalLatency(30 * MS)
    changes = [a.add(5 * MS) for _ in range(EVERY)]  # on time: the configured wait stays
    assert changes == [None] * EVERY and a.wait_ns == 30 * MS
    rng = np.random.default_rng(0)
    late = rng.uniform(40 * MS, 80 * MS, WINDOW)  # a hop that delays 40-80 ms
    new = [w for x in late if (w := a.add(int(x))) is not None]
    assert new and a.wait_ns == pytest.approx(MARGIN * np.percentile(late, 99), rel=0.01)
    for _ in range(WINDOW):
        a.add(10**10)  # absurdly late: capped
    assert a.wait_ns == MAX_WAIT_NS
    for _ in range(WINDOW):
        a.add(0)  # the delay went away: back to the configured wait
    assert a.wait_ns == 30 * MS


@pytest.fixture(scope="module")
def flight() -> SyntheticFlight:
    return simulate(load_platform(load_platform_config("tp2")), 3.0, seed=2, settle_s=5.0)


def _run(fl: SyntheticFlight, cmd_wait_ns: int, delay_ns: int) -> tuple[ResourceManager, dict]:
    """Commands (50 Hz, the timer's period) arrive ``delay_ns`` after the IMU sample of their
    stamp; the final state of every epoch kept."""
    cfg = load_platform_config("tp2")
    rm = build_vdm(cfg, TruthInit(load_platform(cfg), fl, 0), fl.u[0], reduce_after_s=-1.0)
    rm.set_wait("cc", cmd_wait_ns)
    out: dict[int, np.ndarray] = {}
    rm.on_epoch = lambda k, r, replay: out.__setitem__(k, r.ekf.x.copy())
    queued: list[tuple[int, np.ndarray]] = []
    n_cc = 0
    for s, t, m in fl.messages:
        if t <= rm.t0_ns:
            continue
        if s == keys.CC:
            n_cc += 1
            if n_cc % 2 == 0:  # the synthetic flight commands at 100 Hz, an autopilot at 50 Hz
                queued.append((t, np.array(m.u)))  # type: ignore[attr-defined]
            continue
        while queued and queued[0][0] + delay_ns <= t:
            rm.push_command(*queued.pop(0))
        if s in STREAMS and STREAMS[s] in rm.streams:
            z, R = rm.streams[STREAMS[s]].sensor.measurement(m)
            rm.push_measurement(STREAMS[s], t, z, R)
        rm.step(t)
    for c in queued:
        rm.push_command(*c)
    rm.step(int(fl.t_ns[-1]))
    return rm, out


def test_a_longer_command_wait_changes_no_epoch_only_the_recomputation(
    flight: SyntheticFlight,
) -> None:
    short, a = _run(flight, 30 * MS, 60 * MS)  # the default wait, commands 60 ms late
    long_, b = _run(flight, 100 * MS, 60 * MS)  # the wait the service would learn
    late_short, late_long = short.stats()["cc"].late, long_.stats()["cc"].late
    print("late", late_short, late_long, "replayed", short.n_replayed_epochs,
          long_.n_replayed_epochs)  # fmt: skip
    # (the few left: commands whose stamps jitter past the 20-ms period the timer expects)
    assert late_short > 100 and late_long < late_short / 20
    assert long_.n_replayed_epochs < short.n_replayed_epochs / 20
    common = sorted(set(a) & set(b))
    assert len(common) > 200
    for k in common:
        assert np.allclose(a[k], b[k], rtol=0, atol=1e-9), k
