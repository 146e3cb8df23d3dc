"""The live (resumable) simulator against the one-shot run: truth, commands, every message."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

from shared import keys
from vdm_estimator.sim.integrate import run_loop, run_span
from vdm_estimator.sim.live import LiveSim, prepare
from vdm_estimator.sim.output import Item, messages, t0_ns
from vdm_estimator.sim.runner import SimRun, SimSettings, SimulationError, simulate


def _fly(sim: LiveSim, chunks: list[float]) -> list[list[Item]]:
    out: list[list[Item]] = []
    i = 0
    while not sim.done:
        out.append(sim.advance(chunks[i % len(chunks)]))
        i += 1
    return out


def test_run_span_pieces_equal_run_loop() -> None:
    f = prepare("short_delta", SimSettings(seed=1, duration_s=12.0))
    dt_ap, floor = 1.0 / f.clock.rate_hz, f.ground + 5.0
    s_ap = np.zeros(9)
    s_ap[7] = f.h0  # S_HCMD
    store, cmds, _, status = run_loop(f.trim.x, f.trim.u, f.model.P, f.AP, f.legs,
                                      s_ap.copy(), f.wind, f.tick, f.dt, dt_ap, f.store_every,
                                      floor)  # fmt: skip
    x, u, s = f.trim.x.copy(), f.trim.u.copy(), s_ap.copy()
    bounds = [0, 1, 7, 1000, 1001, 3333, f.n_steps, f.n_steps + 1]  # any step, not only rows
    parts = [run_span(x, u, f.model.P, f.AP, f.legs, s, f.wind, f.tick, f.dt, dt_ap,
                      f.store_every, floor, a, b)
             for a, b in zip(bounds[:-1], bounds[1:], strict=True)]  # fmt: skip
    assert status == 0 and all(p[2] == 0 for p in parts)
    np.testing.assert_array_equal(np.vstack([p[0] for p in parts]), store)
    np.testing.assert_array_equal(np.vstack([p[1] for p in parts]), cmds)
    assert len(store) == 1201 and len(cmds) == pytest.approx(600, abs=2)


def test_chunked_flight_is_the_one_shot_flight(short_run: SimRun) -> None:
    sim = LiveSim("short", SimSettings(seed=3))
    chunks = _fly(sim, [7.3])
    assert len(chunks) == 13 and sim.t_s == pytest.approx(90.0) and sim.chunks == 13
    assert sim.advance(1.0) == []
    got = [it for c in chunks for it in c]
    want = messages(short_run)
    # truth and commands first (clearer failures), then every stream bit-identical
    for suffix in (keys.REFERENCE_TRUTH, keys.CC, keys.CC_RAW, keys.IMU, keys.GNSS_POS):
        assert [it for it in got if it[0] == suffix] == [it for it in want if it[0] == suffix]
    assert got == want
    counts = Counter(s for s, _, _ in got)
    assert counts[keys.IMU] == 9000 and counts[keys.GNSS_POS] == 451
    assert counts[keys.REFERENCE_TRUTH] == 1801 and counts[keys.TIME_SYNC] == 90


def test_each_chunk_holds_what_arrives_in_its_span() -> None:
    st = SimSettings(seed=5, duration_s=15.0)
    sim = LiveSim("short", st)
    got: list[Item] = []
    late = 0
    sizes = [0.5, 0.01, 1.27, 0.3]
    while not sim.done:
        lo_ns = t0_ns() + round(sim.t_s * 1e9)
        c = sim.advance(sizes[sim.chunks % len(sizes)])
        hi_ns = t0_ns() + round(sim.t_s * 1e9)
        logs = [t for _, t, _ in c]
        assert logs == sorted(logs)
        assert all(lo_ns <= t for t in logs)
        if not sim.done:  # the last chunk also holds what arrives after the end
            assert all(t < hi_ns for t in logs)
        # GNSS stamped before this span, arriving in it (latency)
        late += sum(1 for s, _, m in c if s == keys.GNSS_POS and m.t_ns < lo_ns)
        got += c
    assert late >= 3
    assert got == messages(simulate("short", st))


def test_crash_raises() -> None:
    sim = LiveSim("short", SimSettings(seed=0, duration_s=10.0))
    assert sim.advance(2.0)
    sim.flight = replace(sim.flight, ground=sim.flight.h0)  # the floor is now 5 m above us
    with pytest.raises(SimulationError, match="hit the ground at t=2.0"):
        sim.advance(1.0)
    with pytest.raises(ValueError, match="seconds must be > 0"):
        LiveSim("calm", SimSettings(duration_s=1.0)).advance(0.0)
    with pytest.raises(KeyError, match="unknown scenario"):
        LiveSim("nope")
