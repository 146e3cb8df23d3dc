"""How the VDM service degrades under overload: it sheds whole epochs, by design.

A VDM that cannot keep up (a CPU shared with other processes, a replay faster than it runs)
falls behind: its inbox fills and, once full, the inbox drops whatever sample arrives, IMU
included, so epochs are predicted without their own IMU sample and the commands in force are
whichever happened to survive. Measured before this policy: rtf15 replayed at 24x dropped
25 925 samples and the error reached 340 m.

:class:`ShedPolicy` acts long before that. From the inbox backlog (samples waiting) it chooses
the filter's span (``ResourceManager.span``, ``core/manager.py``): every epoch while the backlog
is under ``HIGH`` of the inbox, every 2nd epoch above it, every 4th above ``2 * HIGH``, every
``MAX_SPAN``-th above ``3 * HIGH``; back to every epoch once the backlog is under ``LOW``
(hysteresis: the span only grows while the backlog is high). With span ``n`` the filter predicts
once over ``n`` periods with the command in force at the start (the commands of the skipped
epochs are dropped whole), fuses only the run epoch's own IMU (never an IMU sample of an epoch
it predicts is lost; those of the skipped epochs are dropped whole) and every GNSS fix. The
cost per flight second falls about ``n`` times (prediction, IMU update, solution and encoding
are per epoch).

It says so: the epochs run this way carry the ``overload`` health bit on ``nav/vdm`` (advisory;
a ground station's STATUSTEXT names it), the status counts ``shed_epochs`` and ``shed_samples``
and reports the span as the metric ``span``, and every change of span is logged with the
backlog that caused it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from vdm_estimator.core.manager import MAX_SPAN

log = logging.getLogger(__name__)

HIGH = 0.25  # backlog (fraction of the inbox) above which the span doubles
LOW = 0.02  # backlog under which the filter runs every epoch again


@dataclass
class ShedPolicy:
    """The filter span for an inbox backlog (module doc)."""

    capacity: int  # inbox size [samples]
    high: float = HIGH
    low: float = LOW
    max_span: int = MAX_SPAN
    span: int = 1

    def __post_init__(self) -> None:
        if not 0.0 < self.low < self.high <= 1.0 / 3.0:
            raise ValueError(
                f"ShedPolicy: need 0 < low < high <= 1/3, got low={self.low}, high={self.high}"
            )
        if not 1 <= self.max_span <= MAX_SPAN:
            raise ValueError(f"ShedPolicy: max_span must be in 1..{MAX_SPAN}, got {self.max_span}")

    def update(self, backlog: int) -> int:
        """The span for ``backlog`` waiting samples (logged when it changes)."""
        fill = backlog / self.capacity
        span = self.span
        if fill < self.low:
            span = 1
        else:
            level = min(int(fill / self.high), 3)  # 0 under high, 1, 2, 3 above 3 x high
            span = max(span, min(self.max_span, (1, 2, 4, 8)[level]))
        if span != self.span:
            if span > 1:
                log.warning("VDM overloaded (%d samples waiting, %.0f %% of the inbox): running "
                            "every %d. epoch, the other epochs' commands and IMU dropped whole",
                            backlog, 100.0 * fill, span)  # fmt: skip
            else:
                log.warning("VDM caught up (%d samples waiting): every epoch again", backlog)
            self.span = span
        return span
