"""Stamp plausibility: no single sample moves a service's flight clock far ahead.

A service's flight clock is the newest stamp it accepted over its stamped streams (sensors,
commands). One sample stamped 600 s ahead would move it there: an estimator then predicts 60 000
invented epochs and refuses the real samples as too old. :class:`StampGuard` rejects (reason
``future``) a stamp more than ``max_ahead_s`` beyond the clock, so one accepted sample advances
the clock by at most ``max_ahead_s`` (at 100 Hz, 200 epochs for the default 2 s).

A real jump (an ingest restarted after a long gap, a replay started further on) is accepted
once ``confirm`` consecutive far-ahead samples agree with each other (each within ``max_ahead_s``
of the previous one); the first ``confirm - 1`` of them are rejected. Counted as ``clock_jumps``.

After samples were lost (a service's inbox overflowed) the flight clock cannot judge the next
stamp: :meth:`StampGuard.resync` makes the next stamp be taken as the first one (counted
``clock_resyncs``; the host-clock check, when on, still applies).

Live mode (``host_ahead_s`` set): a stamp more than that beyond the host clock (as GPS time) is
also ``future``; this holds for the first sample too, which the flight clock cannot judge.
"""

from __future__ import annotations

from collections.abc import Callable

FUTURE = "future"


class StampGuard:
    """See the module docstring. ``now_ns`` gives the host clock as GPS ns (live mode)."""

    def __init__(
        self,
        max_ahead_s: float = 2.0,
        confirm: int = 10,
        host_ahead_s: float | None = None,
        now_ns: Callable[[], int] | None = None,
    ) -> None:
        if not max_ahead_s > 0 or confirm < 1:
            raise ValueError(f"StampGuard: max_ahead_s > 0 and confirm >= 1 ({max_ahead_s})")
        if host_ahead_s is not None and now_ns is None:
            raise ValueError("StampGuard: host_ahead_s needs a host clock (now_ns)")
        self.max_ahead_ns = round(max_ahead_s * 1e9)
        self.confirm = int(confirm)
        self.host_ahead_ns = None if host_ahead_s is None else round(host_ahead_s * 1e9)
        self._now = now_ns
        self.clock_ns: int | None = None
        self.jumps = 0
        self.resyncs = 0
        self._run_last: int | None = None
        self._run_n = 0

    def resync(self) -> None:
        """Samples were lost: take the next stamp as the flight clock (see the module doc)."""
        if self.clock_ns is not None:
            self.resyncs += 1
        self.clock_ns = None
        self._run_last, self._run_n = None, 0

    def check(self, t_ns: int) -> str | None:
        """Accept ``t_ns`` (None, the clock advances) or give the reason it is rejected."""
        if self.host_ahead_ns is not None and self._now is not None:
            now = self._now()
            if t_ns > now + self.host_ahead_ns:
                return f"{FUTURE}: stamp {(t_ns - now) * 1e-9:.3f} s ahead of the host clock"
        clock = self.clock_ns
        if clock is None or t_ns <= clock + self.max_ahead_ns:
            self.clock_ns = t_ns if clock is None else max(clock, t_ns)
            self._run_last, self._run_n = None, 0
            return None
        last = self._run_last
        if last is not None and abs(t_ns - last) <= self.max_ahead_ns:
            self._run_n += 1
        else:
            self._run_n = 1
        self._run_last = t_ns
        if self._run_n >= self.confirm:
            self.clock_ns = t_ns
            self.jumps += 1
            self._run_last, self._run_n = None, 0
            return None
        return f"{FUTURE}: stamp {(t_ns - clock) * 1e-9:.3f} s beyond the flight clock"
