"""``vdmnav simulate`` progress: flying in reported spans gives the same flight."""

from __future__ import annotations

import io

import numpy as np

from shared.progress import Progress
from vdm_estimator.sim.runner import PROGRESS_SPAN_S, SimRun, SimSettings, simulate


class FakeTty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_spans_give_the_same_flight(short_run: SimRun) -> None:
    # Given the session's 90-s flight flown in one compiled call
    bars: list[Progress] = []
    reported: list[float] = []

    def make(label: str, total_s: float) -> Progress:
        bar = Progress(total_s, label, stream=FakeTty(), interval_s=0.0)
        orig = bar.update
        bar.update = lambda t: (reported.append(t), orig(t))[-1]  # type: ignore[method-assign]
        bars.append(bar)
        return bar

    # When the same flight is flown with progress reported
    run = simulate("short", SimSettings(seed=3), make)
    # Then it is bit-identical, and progress ran span by span to the whole flight
    assert np.array_equal(run.store, short_run.store)
    assert np.array_equal(run.cmds, short_run.cmds)
    assert len(bars) == 1 and bars[0].label == "simulate short"
    assert bars[0].total_s == short_run.duration_s
    steps = np.diff(reported)
    assert np.all(steps >= 0) and np.allclose(steps[:-2], PROGRESS_SPAN_S)
    assert reported[-1] == short_run.duration_s
    text = bars[0].stream.getvalue()  # type: ignore[attr-defined]
    assert text.endswith("\n") and f"{short_run.duration_s:.1f} / " in text
