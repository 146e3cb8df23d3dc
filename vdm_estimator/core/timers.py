"""Per-sensor timers: expected period, waiting time for late data, retention (VDMNav Sec. IV-C).

The timer is the heartbeat of a stream. Knowing when the next sample is expected, it tells the
resource manager whether the filter should wait before passing a given epoch (the sample is due
and the waiting time has not run out) or proceed (not due, arrived, or waited long enough, so
missing data never stalls the solution).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class TimerStats:
    """Counters of one stream (monotonic, never reset)."""

    received: int = 0
    late: int = 0  # arrived after the filter had passed its epoch (back-propagated)
    too_old: int = 0  # older than the retention: dropped
    duplicate: int = 0
    out_of_order: int = 0
    missed: int = 0  # the filter stopped waiting for a due sample
    accepted: int = 0  # passed the innovation gate
    rejected: int = 0  # failed the innovation gate
    recovered: int = 0  # force-fused by the rejection-recovery policy (counted in accepted too)
    withheld: int = 0  # not fused: the health monitor has not validated the sensor (pitot)
    shed: int = 0  # not fused: its epoch was skipped by load shedding (core/manager.py)
    nis_dof_sum: float = 0.0  # sum over gated samples of NIS / dimension (mean: / (acc + rej))


@dataclass
class SensorTimer:
    """Timer of one stream.

    Parameters
    ----------
    name
        Stream name (for messages).
    period_ns
        Expected sample period [ns] (> 0).
    wait_ns
        How long past a due time the filter waits for the sample [ns] (>= 0).
    """

    name: str
    period_ns: int
    wait_ns: int
    last_t_ns: int | None = None
    stats: TimerStats = field(default_factory=TimerStats)
    _missed_due_ns: int | None = None

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ValueError(f"timer {self.name!r}: period must be > 0 ns, got {self.period_ns}")
        if self.wait_ns < 0:
            raise ValueError(f"timer {self.name!r}: wait must be >= 0 ns, got {self.wait_ns}")

    def expected_ns(self) -> int | None:
        """GPS time at which the next sample is due (None before the first sample)."""
        return None if self.last_t_ns is None else self.last_t_ns + self.period_ns

    def on_sample(self, t_ns: int) -> None:
        """Record the arrival of a sample stamped ``t_ns`` (any order)."""
        self.stats.received += 1
        if self.last_t_ns is None or t_ns > self.last_t_ns:
            self.last_t_ns = t_ns

    def must_wait(self, due_before_ns: int, now_ns: int) -> bool:
        """Whether the filter must wait before processing samples stamped < ``due_before_ns``.

        True when the next sample is due before ``due_before_ns`` and ``now_ns`` is still within
        the waiting time after its due time. Counts a miss once per due time when giving up.
        """
        if self.last_t_ns is None:
            return False
        exp = self.last_t_ns + self.period_ns
        if exp >= due_before_ns:
            return False
        if now_ns < exp + self.wait_ns:
            return True
        if self._missed_due_ns != exp:
            self._missed_due_ns = exp
            self.stats.missed += 1
        return False
