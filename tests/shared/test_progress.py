"""shared/progress.py: drawn on a terminal only, rate-limited by the (injected) wall clock."""

from __future__ import annotations

import io

from shared.progress import Progress


class FakeTty(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


class Clock:
    """A wall clock the test moves by hand [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_terminal_line_has_flight_time_speed_and_eta() -> None:
    # Given a terminal and a clock 10 s after the start, 450 of 900 s of flight done
    out, clock = FakeTty(), Clock()
    p = Progress(900.0, "navigate vdm", stream=out, clock=clock)
    clock.t += 10.0
    p.update(450.0)
    # Then one line, drawn with '\r': 45x real time, 450 s of flight left -> 10 s
    text = out.getvalue()
    assert text == "\rnavigate vdm: 450.0 / 900.0 s flight (50.0 %), 45.0x real time, ETA 0:10"
    p.close()
    assert out.getvalue().endswith("\n") and out.getvalue().count("\n") == 1


def test_not_a_terminal_prints_nothing() -> None:
    out, clock = io.StringIO(), Clock()
    with Progress(60.0, "simulate", stream=out, clock=clock) as p:
        assert not p.enabled and p.callback() is None
        for k in range(100):
            clock.t += 1.0
            p.update(float(k))
    assert out.getvalue() == ""


def test_quiet_on_a_terminal_prints_nothing() -> None:
    out = FakeTty()
    with Progress(60.0, "x", stream=out, enabled=False) as p:
        p.update(30.0)
    assert out.getvalue() == ""


def test_redraws_at_most_every_interval() -> None:
    # Given updates every 10 ms of wall time for 2 s
    out, clock = FakeTty(), Clock()
    p = Progress(1000.0, "x", stream=out, clock=clock, interval_s=0.2)
    for k in range(200):
        clock.t += 0.01
        p.update(float(k))
    # Then a redraw every 0.2 s: 10 of them, not 200
    assert p.n_drawn == out.getvalue().count("\r") == 10
    p.close()
    assert p.n_drawn == 11  # the final state
    p.close()
    assert p.n_drawn == 11  # closing twice draws nothing more


def test_callback_measures_from_the_origin_and_pads_shorter_lines() -> None:
    out, clock = FakeTty(), Clock()
    p = Progress(1e4, "navigate", stream=out, clock=clock, interval_s=0.0)
    cb = p.callback(t0_ns=5_000_000_000)
    assert cb is not None
    clock.t += 1.0
    cb(5_000_000_000 + 1234 * 10**9)
    assert "1234.0 / 10000.0 s flight (12.3 %), 1234.0x real time" in out.getvalue()
    first = out.getvalue()
    cb(5_000_000_000 + 2 * 10**9)  # a shorter line overwrites the whole longer one
    second = out.getvalue()[len(first) :]
    assert second.startswith("\r") and len(second) == len(first)


def test_eta_unknown_before_any_flight_time_and_hours_later() -> None:
    out, clock = FakeTty(), Clock()
    p = Progress(7200.0, "x", stream=out, clock=clock)
    assert p.line().endswith("--x real time, ETA --:--")
    clock.t += 100.0
    p.done_s = 100.0  # 1x real time: 7100 s left
    assert p.line().endswith("1.0x real time, ETA 1:58:20")
