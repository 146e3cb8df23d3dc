"""Low-latency output of the VDM service: the filter's newest epoch predicted ahead.

The resource manager waits (up to the GNSS timers' ``wait_s``) for a due GNSS sample before it
passes an epoch, so its solution is up to ``wait_s`` old. :class:`Predictor` runs a copy of the
filter state from the manager's current epoch to the newest epoch the zero-latency streams
(IMU, ...) have reached: each epoch is a prediction with the command in force (zero-order
hold) and the update with that epoch's buffered zero-latency samples, exactly as the manager
runs an epoch but without the GNSS sample that is still on its way. The manager's own state,
timers and buffers are never touched (its solution stays the offline runner's); the copy is
re-seeded from the manager whenever the manager advances.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable

import numpy as np

from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.model import Arr

Meas = tuple[str, Arr, Arr]  # (stream name, z, R)
PredictCallback = Callable[[int, EKF], None]


class Predictor:
    """Predicted epochs ahead of a :class:`ResourceManager` (public EKF API only)."""

    def __init__(self, rm: ResourceManager) -> None:
        self.rm = rm
        self.ekf: EKF | None = None
        self.k = -1  # epoch of the predicted state (-1: not seeded)
        self._seed = (-1, -1)  # manager (epoch, rollbacks) the copy was seeded from
        self._meas: defaultdict[int, list[Meas]] = defaultdict(list)
        self._cmds: list[tuple[int, Arr]] = []  # (t_ns, u), increasing t_ns
        self._work: dict[str, tuple[Arr, Arr]] = {}

    def add_measurement(self, name: str, t_ns: int, z: Arr, R: Arr) -> None:
        """Keep a zero-latency sample (also pushed into the manager) for the predicted epochs."""
        self._meas[self.rm.epoch_of(t_ns)].append((name, z, R))

    def add_command(self, t_ns: int, u: Arr) -> None:
        """Keep a command (also pushed into the manager); out-of-order ones are inserted."""
        cmds = self._cmds
        if cmds and t_ns < cmds[-1][0]:
            cmds.append((t_ns, u))
            cmds.sort(key=lambda c: c[0])
        else:
            cmds.append((t_ns, u))

    def _command(self, t_ns: int) -> Arr:
        for t, u in reversed(self._cmds):
            if t <= t_ns:
                return u
        return self.rm.u0

    def run(self, k_new: int, on_epoch: PredictCallback | None = None) -> int:
        """Predict the epochs after ``max(k, rm.k)`` up to ``k_new``, calling ``on_epoch(j,
        ekf)`` after each; the copy is re-seeded first if the manager moved (advanced, rolled
        back or switched layout). Returns the number of epochs predicted."""
        rm = self.rm
        ekf = self.ekf
        if (
            (rm.k, rm.n_rollbacks) != self._seed
            or ekf is None
            or ekf.platform is not rm.ekf.platform
        ):
            ekf = self._seed_from_manager()
        n = 0
        for j in range(self.k + 1, k_new + 1):
            self._epoch(ekf, j)
            n += 1
            if on_epoch is not None:
                on_epoch(j, ekf)
        self._prune()
        return n

    def _seed_from_manager(self) -> EKF:
        rm = self.rm
        ekf = self.ekf
        if ekf is None or ekf.platform is not rm.ekf.platform:
            ekf = self.ekf = EKF(rm.ekf.platform, rm.ekf.x, rm.ekf.P)
            self._work = {}
        else:
            ekf.x[:] = rm.ekf.x
            ekf.P[:] = rm.ekf.P
        ekf.coasting = rm.ekf.coasting
        self.k = rm.k
        self._seed = (rm.k, rm.n_rollbacks)
        return ekf

    def _epoch(self, ekf: EKF, j: int) -> None:
        rm = self.rm
        t_prev = rm.t0_ns + (j - 1) * rm.period_ns
        ekf.predict(self._command(t_prev), rm.dt)
        u = self._command(t_prev + rm.period_ns)
        batch = self._meas.get(j, ())
        for name, stream in rm.streams.items():
            for n, z, R in batch:
                if n == name:
                    y, H = self._arrays(name, stream.sensor.dim, ekf.P.shape[0])
                    ekf.update(stream.sensor, z, R, u, y, H)
        self.k = j

    def _arrays(self, name: str, m: int, n_dx: int) -> tuple[Arr, Arr]:
        w = self._work.get(name)
        if w is None or w[1].shape != (m, n_dx):
            w = (np.zeros(m), np.zeros((m, n_dx)))
            self._work[name] = w
        return w

    def _prune(self) -> None:
        k_old = self.rm.k
        for e in [e for e in self._meas if e <= k_old]:
            del self._meas[e]
        t_old = self.rm.t0_ns + k_old * self.rm.period_ns
        i = 0
        while i + 1 < len(self._cmds) and self._cmds[i + 1][0] <= t_old:
            i += 1
        del self._cmds[:i]
