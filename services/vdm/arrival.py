"""How late a stream's samples reach the VDM service, and how long its filter should wait.

In the service graph the commands reach the VDM through the time-sync service and GNSS through
its own path, so they arrive after IMU samples stamped later than they are. Measured on rtf15
replayed at 4x: with the commands' fixed 30-ms wait (flight time), 17 commands a second came
after the filter had passed their epoch and each was back-propagated over several epochs: a
quarter of the VDM's time. A wall-clock delay of a hop is a flight-time delay times the replay
speed, so no fixed wait suits every speed and load.

:class:`ArrivalLatency` keeps the lateness of a stream's recent samples on arrival (the
service's flight clock, the newest IMU/baro/... stamp, minus the sample's stamp) and proposes a
waiting time: the configured one, or ``MARGIN`` times the 99th percentile of the last
``WINDOW`` latenesses if that is longer, at most ``MAX_WAIT_NS``. Waiting longer changes no
result (a later sample is back-propagated exactly): it only saves the recomputation, while the
predicted output (:mod:`services.vdm.predictor`) keeps ``nav/vdm``'s latency. This is the
fusion horizon of PX4 EKF2 (the filter runs behind by the sensors' delay, an output predictor
brings the solution to the present), with the delay measured instead of configured. In the
service's ``wait`` latency mode, which publishes only the filter's epochs, a longer wait is also
a later ``nav/vdm``; ``rollback`` mode keeps its waits (services.vdm.service.ADAPTIVE_WAIT).
"""

from __future__ import annotations

from collections import deque

import numpy as np

WINDOW = 500  # latenesses kept per stream
EVERY = 50  # samples between two re-estimates
MARGIN = 1.25  # wait = MARGIN x p99 lateness
MAX_WAIT_NS = 1_000_000_000  # never wait more than 1 s of flight


class ArrivalLatency:
    """Lateness of one stream's samples and the waiting time it suggests (module doc)."""

    def __init__(self, base_wait_ns: int) -> None:
        self.base_ns = int(base_wait_ns)
        self.wait_ns = self.base_ns
        self._late: deque[int] = deque(maxlen=WINDOW)
        self._n = 0

    def add(self, late_ns: int) -> int | None:
        """Record one sample's lateness [ns]; the new waiting time when it changed, else None."""
        self._late.append(max(int(late_ns), 0))
        self._n += 1
        if self._n % EVERY:
            return None
        p99 = float(np.percentile(np.fromiter(self._late, dtype=np.float64), 99.0))
        wait = int(min(max(self.base_ns, MARGIN * p99), MAX_WAIT_NS))
        if wait == self.wait_ns:
            return None
        self.wait_ns = wait
        return wait
