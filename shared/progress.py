"""A one-line progress report of a long command on a terminal.

``vdmnav navigate``, ``simulate``, ``identify``, ``import`` (and ``report`` through them) draw
``label: 123.4 / 900.0 s flight (13.7 %), 45.2x real time, ETA 0:14`` on stderr, redrawn in place
with ``'\\r'`` at most every ``interval_s`` seconds of wall time, only when the stream is a
terminal and the command was not given ``--quiet``. The core libraries never print: their loops
take an optional :data:`ProgressFn` that the command layer makes with :meth:`Progress.callback`.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import TextIO

#: called by a loop with the flight time it has reached, as a time stamp [ns] (a message's
#: ``t_ns`` in GPS time, or ns since the flight start; :meth:`Progress.callback` takes the
#: origin)
ProgressFn = Callable[[int], None]

#: default shortest wall time between two redraws [s] (at most 5 a second)
INTERVAL_S = 0.2


def add_quiet_argument(parser: argparse.ArgumentParser) -> None:
    """``-q/--quiet`` on a subcommand: no progress line."""
    parser.add_argument(
        "-q", "--quiet", action="store_true",
        help="no progress line on stderr (drawn only on a terminal anyway)",
    )  # fmt: skip


def _clock_text(seconds: float) -> str:
    """``0:14``, ``12:05``, ``1:02:03``; ``--:--`` when unknown."""
    if not math.isfinite(seconds) or seconds < 0:
        return "--:--"
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress over ``total_s`` seconds of flight, drawn on ``stream`` (default stderr).

    ``enabled``: None draws only when ``stream.isatty()``; False never (``--quiet``). ``clock``
    is the wall clock [s] (injectable for tests). Use as a context manager, or call
    :meth:`close` (the last line is drawn, then a newline)."""

    def __init__(
        self,
        total_s: float,
        label: str,
        stream: TextIO | None = None,
        enabled: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
        interval_s: float = INTERVAL_S,
    ) -> None:
        self.total_s = max(float(total_s), 0.0)
        self.label = label
        self.stream: TextIO = sys.stderr if stream is None else stream
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty()) if callable(isatty) else False
        self.enabled = enabled
        self.interval_s = interval_s
        self._clock = clock
        self._t_start = clock()
        self._t_drawn = -math.inf
        self._width = 0
        self._closed = False
        self.done_s = 0.0
        self.n_drawn = 0

    @classmethod
    def for_command(cls, total_s: float, label: str, quiet: bool) -> Progress:
        """On stderr, shown on a terminal unless ``quiet``."""
        return cls(total_s, label, enabled=False if quiet else None)

    def callback(self, t0_ns: int = 0) -> ProgressFn | None:
        """A :data:`ProgressFn` reporting ``(t_ns - t0_ns)`` as the flight time done; None when
        nothing is drawn (so a loop skips the call altogether)."""
        if not self.enabled:
            return None

        def at(t_ns: int) -> None:
            self.update((t_ns - t0_ns) * 1e-9)

        return at

    def update(self, done_s: float) -> None:
        """Record ``done_s`` seconds of flight done; redraw if ``interval_s`` has passed."""
        if not self.enabled or self._closed:
            return
        self.done_s = done_s
        now = self._clock()
        if now - self._t_drawn >= self.interval_s:
            self._draw(now)

    def line(self, now: float | None = None) -> str:
        """The progress text at wall time ``now`` (default: the clock's)."""
        wall = (self._clock() if now is None else now) - self._t_start
        done = min(max(self.done_s, 0.0), self.total_s) if self.total_s > 0 else self.done_s
        pct = f" ({100.0 * done / self.total_s:.1f} %)" if self.total_s > 0 else ""
        speed = done / wall if wall > 0 else math.nan
        eta = (self.total_s - done) / speed if speed > 0 else math.nan
        rate = f"{speed:.1f}x" if math.isfinite(speed) else "--x"
        return (f"{self.label}: {done:.1f} / {self.total_s:.1f} s flight{pct}, {rate} real time, "
                f"ETA {_clock_text(eta)}")  # fmt: skip

    def _draw(self, now: float) -> None:
        text = self.line(now)
        pad = " " * max(self._width - len(text), 0)  # clear the tail of a longer line
        self.stream.write("\r" + text + pad)
        self.stream.flush()
        self._width = len(text)
        self._t_drawn = now
        self.n_drawn += 1

    def close(self) -> None:
        """Draw the final state and end the line (nothing when disabled); idempotent."""
        if self._closed:
            return
        if self.enabled:
            self._draw(self._clock())
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


#: makes the :class:`Progress` of one pass: ``(label, total_s) -> Progress``
ProgressFactory = Callable[[str, float], Progress]


def silent(label: str, total_s: float) -> Progress:
    """A :data:`ProgressFactory` that never draws (the libraries' default)."""
    return Progress(total_s, label, enabled=False)


def command_progress(quiet: bool) -> ProgressFactory:
    """The factory a command passes to a library: on stderr, drawn on a terminal unless
    ``quiet``."""

    def make(label: str, total_s: float) -> Progress:
        return Progress.for_command(total_s, label, quiet)

    return make
