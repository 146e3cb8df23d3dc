"""INS/GNSS error-state EKF (15 states, or 18 with wind) with delayed-measurement fusion.

Error state ``[dp_NED (m), dv_n (m/s), dtheta_b (rad), db_a (m/s^2), db_g (rad/s), (dw_n)]``,
body-frame attitude error ``q = q_hat (x) Exp(dtheta)`` (``docs/conventions.md``).
Covariance propagation: the transition ``Phi`` is accumulated at the IMU rate and folded into
``P = Phi (P + Q dT/2) Phi^T + Q dT/2`` every ``fold_every`` samples and before each update.
Updates: chi-square gate on the NIS, Joseph form, symmetrised.
Delayed measurements (stamped up to ``max_delay_s`` in the past) are fused at their own time: the
filter is restored to the last snapshot not later than the stamp (one every ``fold_every`` IMU
samples, and one after each delayed update), re-propagated with buffered IMU samples to the
stamp, updated, and re-propagated to the current time; every measurement fused since that
snapshot (on arrival or delayed) is fused again on the way, at its own time, so a late GNSS fix
never undoes the airspeed fused on arrival (``flush``). A rejection recovery of the GNSS
velocity re-opens the wind states with it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.stats import chi2

from shared.rotations import quat_normalize
from vdm_estimator.giinav import _kernels as kern
from vdm_estimator.giinav import _meas_kernels as mkern
from vdm_estimator.giinav.config import GiiNavConfig

Arr = npt.NDArray[np.float64]
# A measurement model: state vector, error-state size, dt_off [s] -> (y, H, R)
Model = Callable[[Arr, int, float], tuple[Arr, Arr, Arr]]


@dataclass
class _Snap:
    """The state at ``t_ns`` with every fused measurement up to ``t_incl`` applied."""

    t_ns: int
    x: Arr
    P: Arr
    t_incl: int


@dataclass
class FusionStats:
    """Accepted / rejected (gated) / too-old counters of one measurement kind."""

    accepted: int = 0
    rejected: int = 0
    too_old: int = 0
    recovered: int = 0  # force-fused by the rejection-recovery policy (also counted accepted)


#: Error-state block a rejection recovery re-opens, per measurement kind.
RECOVERY_BLOCKS = {"gnss_pos": slice(0, 3), "gnss_vel": slice(3, 6)}
#: the wind block of the error state (``wind_states``), re-opened with the velocity
WIND_BLOCK = slice(15, 18)


def recovery_index(name: str, n: int) -> npt.NDArray[np.int64]:
    """The error-state elements a rejection recovery of ``name`` re-opens: its block, and for
    the velocity with wind states the wind too (as PX4 EKF2 resets the wind with the velocity):
    a velocity reset under a wind that is wrong is undone by the next airspeed and sideslip
    updates, which pull the velocity back to that wind plus the airspeed, and GNSS velocity is
    refused again (measured: the dead-reckoning baseline at a 10-Hz IMU, after a 5-minute outage,
    20 m/s off for the next eight minutes)."""
    if name == "gnss_vel" and n >= WIND_BLOCK.stop:
        return np.r_[RECOVERY_BLOCKS[name], WIND_BLOCK]
    return np.r_[RECOVERY_BLOCKS[name]]


class InsEkf:
    """Error-state INS EKF. Call :meth:`initialise`, then :meth:`predict` per IMU sample."""

    def __init__(self, config: GiiNavConfig) -> None:
        self.cfg = config
        self.n = 18 if config.wind_states else 15
        self.x = np.zeros(kern.NX)
        self.P = np.eye(self.n)
        self.phi = np.eye(self.n)
        self.t_ns = 0
        self.initialised = False
        self.stats: dict[str, FusionStats] = {}
        self._acc_dt = 0.0
        self._since_fold = 0
        self._since_snap = 0  # IMU samples since the last snapshot
        self._imu: deque[tuple[int, Arr]] = deque()
        self._snaps: deque[_Snap] = deque()
        self._pending: list[tuple[str, int, Model]] = []
        # every measurement fused since the oldest snapshot (on arrival or delayed): a replay
        # from an older snapshot fuses the ones it does not hold again at their time (``flush``)
        self._fused: deque[tuple[str, int, Model]] = deque()
        self._t_incl = 0  # newest measurement time applied to the state
        self._gates: dict[int, float] = {}
        self._reject_since: dict[str, int] = {}
        self.last_nis = 0.0
        self._half_dt_ns = 5_000_000
        self._tau_a = config.imu.accel_bias_tau
        self._tau_g = config.imu.gyro_bias_tau
        self._qc = self._build_qc()

    def _build_qc(self) -> Arr:
        imu = self.cfg.imu
        qa, qg = imu.bias_psd()
        d = [imu.vrw**2] * 3
        q = [0.0] * 3 + d + [imu.arw**2] * 3 + [qa] * 3 + [qg] * 3
        if self.n == 18:
            q += [self.cfg.wind_rw**2] * 2 + [self.cfg.wind_rw_down**2]
        return np.array(q)

    def initialise(
        self,
        t_ns: int,
        lla: Arr,
        v_n: Arr,
        q_nb: Arr,
        P0: Arr,
        b_a: Arr | None = None,
        b_g: Arr | None = None,
        w_n: Arr | None = None,
    ) -> None:
        """Set the nominal state at ``t_ns`` and the error covariance ``P0`` (n, n)."""
        P0 = np.asarray(P0, float)
        if P0.shape != (self.n, self.n) or not np.all(np.isfinite(P0)):
            raise ValueError(f"InsEkf.initialise: P0 must be finite ({self.n}, {self.n})")
        self.x[:] = 0.0
        self.x[kern.POS : kern.POS + 3] = lla
        self.x[kern.VEL : kern.VEL + 3] = v_n
        self.x[kern.QUAT : kern.QUAT + 4] = quat_normalize(np.asarray(q_nb, float))
        for sl, val in ((kern.BA, b_a), (kern.BG, b_g), (kern.WIND, w_n)):
            if val is not None:
                self.x[sl : sl + 3] = val
        self.P = 0.5 * (P0 + P0.T)
        self.phi = np.eye(self.n)
        self.t_ns = int(t_ns)
        self._acc_dt, self._since_fold = 0.0, 0
        self._imu.clear()
        self._snaps.clear()
        self._fused.clear()
        self._pending = []
        self._since_snap = 0
        self._t_incl = self.t_ns
        self._snaps.append(_Snap(self.t_ns, self.x.copy(), self.P.copy(), self._t_incl))
        self.initialised = True

    # -- propagation --------------------------------------------------------------------------
    def predict(self, t_ns: int, f_b: Arr, omega_b: Arr) -> None:
        """Propagate with one IMU sample (interval averages [m/s^2], [rad/s], stamped at end)."""
        row = np.empty(7)
        row[1:4] = f_b
        row[4:7] = omega_b
        self.predict_row(int(t_ns), row)

    def predict_row(self, t_ns: int, row: Arr) -> None:
        """As :meth:`predict` with ``row = [_, f_b(3), omega_b(3)]`` (row[0] is overwritten)."""
        dt = (t_ns - self.t_ns) * 1e-9
        if not 0.0 < dt < 1.0:
            raise ValueError(f"InsEkf.predict: IMU time step {dt} s at t_ns={t_ns} not in (0, 1)")
        if self._pending:
            self.flush()
        row[0] = dt
        step = kern.propagate_k(self.x, self.phi, row[None, :], self._tau_a, self._tau_g, True)
        if not math.isfinite(step):
            raise ValueError(f"InsEkf.predict: non-finite IMU sample {row[1:7]} at t_ns={t_ns}")
        self._acc_dt += step
        self._half_dt_ns = (t_ns - self.t_ns) // 2
        self._imu.append((t_ns, row))
        self._since_fold += 1
        self._since_snap += 1
        self.t_ns = t_ns
        if self._since_snap >= self.cfg.fold_every:
            self.fold()
            self._snapshot()
            self._trim()

    def predict_batch(self, t_ns: npt.NDArray[np.int64], rows: Arr) -> None:
        """Propagate over many samples: ``t_ns`` (k,) increasing, ``rows`` (k, 7) as in
        :meth:`predict_row`; folds every ``fold_every`` samples exactly as sample-wise calls."""
        self.flush()
        dts = np.empty(t_ns.size)
        dts[0] = (int(t_ns[0]) - self.t_ns) * 1e-9
        dts[1:] = np.diff(t_ns) * 1e-9
        if not (dts.min() > 0.0 and dts.max() < 1.0):
            raise ValueError(
                f"InsEkf.predict_batch: times not increasing in steps < 1 s after {self.t_ns}"
            )
        rows[:, 0] = dts
        i = 0
        k = t_ns.size
        while i < k:
            j = min(k, i + self.cfg.fold_every - self._since_snap)
            chunk = rows[i:j]
            step = kern.propagate_k(self.x, self.phi, chunk, self._tau_a, self._tau_g, True)
            if not math.isfinite(step):
                raise ValueError(f"InsEkf.predict_batch: non-finite IMU sample near t={t_ns[i]}")
            self._acc_dt += step
            self._since_fold += j - i
            self._since_snap += j - i
            for m in range(i, j):
                self._imu.append((int(t_ns[m]), chunk[m - i]))
            self.t_ns = int(t_ns[j - 1])
            self._half_dt_ns = int(dts[j - 1] * 5e8)
            if self._since_snap >= self.cfg.fold_every:
                self.fold()
                self._snapshot()
                self._trim()
            i = j

    def _run(self, rows: Arr) -> None:
        self._acc_dt += kern.propagate_k(self.x, self.phi, rows, self._tau_a, self._tau_g, True)
        self._since_fold += rows.shape[0]

    def fold(self) -> None:
        """Fold the accumulated transition into P (trapezoidal process noise)."""
        if self._since_fold == 0:
            return
        half_q = np.diag(self._qc * (0.5 * self._acc_dt))
        P = self.phi @ (self.P + half_q) @ self.phi.T + half_q
        self.P = 0.5 * (P + P.T)
        self.phi = np.eye(self.n)
        self._acc_dt, self._since_fold = 0.0, 0

    def _snapshot(self) -> None:
        self._snaps.append(_Snap(self.t_ns, self.x.copy(), self.P.copy(), self._t_incl))
        self._since_snap = 0

    def _trim(self) -> None:
        keep_ns = int((self.cfg.max_delay_s + 0.2) * 1e9)
        while len(self._snaps) > 1 and self._snaps[1].t_ns < self.t_ns - keep_ns:
            self._snaps.popleft()
        t_first = self._snaps[0].t_ns
        while self._imu and self._imu[0][0] <= t_first:
            self._imu.popleft()
        t_held = self._snaps[0].t_incl
        while self._fused and self._fused[0][1] <= t_held:
            self._fused.popleft()

    # -- update -------------------------------------------------------------------------------
    def _gate(self, m: int) -> float:
        if m not in self._gates:
            self._gates[m] = float(chi2.ppf(self.cfg.gate_prob, m))
        return self._gates[m]

    def fuse(self, name: str, t_meas_ns: int, model: Model) -> bool:
        """Fuse a measurement stamped ``t_meas_ns``.

        On-time measurements are fused at once; returns True if accepted by the gate. Delayed
        ones (older than half an IMU interval) are queued and fused at their own time by
        :meth:`flush` (called before the next propagation or read-out); returns True when
        queued, False when older than the kept history (counted as ``too_old``).
        """
        st = self.stats.setdefault(name, FusionStats())
        if t_meas_ns >= self.t_ns - self._half_dt_ns:
            self.flush()
            self.fold()
            ok = self._update(model, (t_meas_ns - self.t_ns) * 1e-9, name, t_meas_ns)
            self._count(st, ok)
            self._fused.append((name, int(t_meas_ns), model))
            self._t_incl = max(self._t_incl, int(t_meas_ns))
            return ok
        if not self._snaps or self._snaps[0].t_ns > t_meas_ns:
            st.too_old += 1
            return False
        self._pending.append((name, int(t_meas_ns), model))
        return True

    @staticmethod
    def _count(st: FusionStats, ok: bool) -> None:
        if ok:
            st.accepted += 1
        else:
            st.rejected += 1

    def flush(self) -> None:
        """Fuse queued delayed measurements: restore the last snapshot that holds no
        measurement newer than the oldest queued one and lies before it, replay the buffered IMU
        samples from there and fuse, in time order at each one's own epoch, the queued
        measurements and every one fused since that snapshot's newest (again, not counted
        twice), then re-propagate to now. Before, the replay dropped what had been fused on
        arrival since the snapshot: a GNSS fix after an outage rewound the dead-reckoning
        baseline (airspeed fused on arrival, no snapshot taken meanwhile) to its last snapshot
        before the outage and replayed the outage as pure inertial coasting."""
        if not self._pending:
            return
        pending = sorted(self._pending, key=lambda it: it[1])
        self._pending = []
        t_now, half = self.t_ns, self._half_dt_ns
        t_old = pending[0][1]
        while len(self._snaps) > 1 and (
            self._snaps[-1].t_ns > t_old or self._snaps[-1].t_incl > t_old
        ):
            self._snaps.pop()
        snap = self._snaps[-1]
        again = [f for f in self._fused if f[1] > snap.t_incl]
        kept = [f for f in self._fused if f[1] <= snap.t_incl]
        # in time order; at equal times what was fused before first, as it was
        items = sorted([(*p, True) for p in pending] + [(*f, False) for f in again],
                       key=lambda it: (it[1], it[3]))  # fmt: skip
        self.x, self.P = snap.x.copy(), snap.P.copy()
        self._t_incl = snap.t_incl
        self.phi = np.eye(self.n)
        self._acc_dt, self._since_fold = 0.0, 0
        imu = [(t, r) for (t, r) in self._imu if t > snap.t_ns]
        i, t_cur = 0, snap.t_ns
        for name, t_m, model, new in items:
            j = i
            while j < len(imu) and imu[j][0] <= t_m + half:
                j += 1
            if j > i:
                self._run(np.array([r for _t, r in imu[i:j]]))
                t_cur, i = imu[j - 1][0], j
            self.fold()
            self.t_ns = t_cur
            ok = self._update(model, (t_m - t_cur) * 1e-9, name, t_m)
            if new:
                self._count(self.stats[name], ok)
            self._t_incl = max(self._t_incl, t_m)
            self._snapshot()
        self._fused = deque(kept + [(n, t, m) for n, t, m, _ in items])
        if i < len(imu):
            self._run(np.array([r for _t, r in imu[i:]]))
        self.t_ns = t_now
        self.fold()
        self._snapshot()

    def _update(self, model: Model, dt_off: float, name: str | None = None, t_ns: int = 0) -> bool:
        """Gated Joseph update. Rejection recovery (as PX4 EKF2's resets after a timeout): when
        every ``name`` sample has been rejected for ``config.recovery_s``, the position (or
        velocity) block is decorrelated and inflated to the innovation and the sample is fused
        with the gate open; counted ``recovered``. Without it a filter that coasted through a
        long outage with a too-small covariance would refuse GNSS for good."""
        y, H, R = model(self.x, self.n, dt_off)
        ok = self._apply(H, R, y, self._gate(y.size))
        if name is None or name not in RECOVERY_BLOCKS:
            return ok
        if ok:
            self._reject_since.pop(name, None)
            return ok
        since = self._reject_since.setdefault(name, t_ns)
        if t_ns - since < self.cfg.recovery_s * 1e9:
            return False
        b = recovery_index(name, self.n)
        inflate = np.resize(y[:3] ** 2 + np.diag(R)[:3], len(b))  # per axis, wind as velocity
        var = np.maximum(np.diag(self.P)[b], inflate)
        self.P[b, :] = 0.0
        self.P[:, b] = 0.0
        self.P[b, b] = var
        ok = self._apply(H, R, y, np.inf)
        if ok:
            self._reject_since.pop(name, None)
            self.stats.setdefault(name, FusionStats()).recovered += 1
        return ok

    def _apply(self, H: Arr, R: Arr, y: Arr, gate: float) -> bool:
        try:
            ok, nis, dx = kern.joseph_update_k(self.P, H, R, y, gate)
        except Exception:  # singular innovation covariance
            return False
        self.last_nis = nis
        if ok:
            self.inject(dx)
        return bool(ok)

    def inject(self, dx: Arr) -> None:
        """Add an error-state correction ``dx`` (n,) to the nominal state (retraction of
        ``docs/conventions.md``: NED-metre position, body-frame attitude, additive rest)."""
        mkern.inject_k(self.x, np.ascontiguousarray(dx, dtype=np.float64))

    def covariance(self) -> Arr:
        """Error covariance at the current time (propagated, not folded), shape (n, n)."""
        self.flush()
        half_q = np.diag(self._qc * (0.5 * self._acc_dt))
        return np.asarray(self.phi @ (self.P + half_q) @ self.phi.T + half_q)
