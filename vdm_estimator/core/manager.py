"""Resource manager: buffers, timers, epoch scheduling and back-propagation (VDMNav Sec. IV-C/D).

The filter runs on a grid of epochs ``t_k = t0 + k * period``. Each epoch it predicts from
``t_{k-1}`` to ``t_k`` with the latest command stamped at or before ``t_{k-1}`` (zero-order hold),
saves the prior ``(x, P)`` of epoch ``k``, then fuses the buffered samples whose stamps round to
``t_k`` (sensors in registration order, samples in time order).

A sample (or command) that arrives after the filter has passed its epoch, but within the
retention, triggers back-propagation: the saved prior of that epoch is restored and the epochs up
to the present are re-run from the buffers. Older samples are dropped and counted. The filter
advances past an epoch as soon as no timer says a due sample is still within its waiting time, so
missing data never stalls the solution.

Load shedding (:attr:`ResourceManager.span`, set by the owner; 1 = every epoch, the default and
what the offline runner always uses): with ``span = n > 1`` the filter runs only every n-th
epoch (once ``n`` epochs are due: whole spans only), one prediction over ``n * period`` with the
command in force at its start (so the commands of the skipped epochs are never used), and fuses
at the run epoch ``j``:

- of a stream faster than the span (the IMU, and baro/airspeed/rpm when the span is longer
  than their period), only the samples of epoch ``j`` itself; those of the skipped epochs are
  dropped whole and counted ``shed`` (never the IMU of an epoch the filter predicts: an epoch is
  either predicted with its own samples or not run at all);
- of a slower stream (GNSS), every sample of the span, so no fix is lost (its time is off by
  at most ``(n - 1) * period``).

The spans are recorded with the saved states, so a late sample back-propagates exactly over the
same grid (a sample of a skipped epoch restores the run epoch covering it).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.health import HealthMonitor, HealthStatus
from vdm_estimator.core.history import StateHistory
from vdm_estimator.core.model import Arr, PlatformModel, SensorModel
from vdm_estimator.core.ringbuffer import Push, RingBuffer
from vdm_estimator.core.timers import SensorTimer, TimerStats

#: Stream name of control commands.
COMMANDS = "cc"
#: longest load-shedding span [epochs] (:attr:`ResourceManager.span`)
MAX_SPAN = 8

_V = TypeVar("_V")
EpochCallback = Callable[[int, "ResourceManager", bool], None]
Converter = Callable[[Arr, Arr], tuple[Arr, Arr]]
SwitchFactory = Callable[[Arr], tuple[PlatformModel, Converter]]
#: ``allow(stream, t_ns, z, R)``: may the rejection recovery force-fuse this sample? An
#: independent check set by the owner (:attr:`ResourceManager.allow_recovery`), e.g. the VDM
#: service's agreement with the conventional filter (``services/vdm/recovery_check.py``)
RecoveryCheck = Callable[[str, int, Arr, Arr], bool]


@dataclass
class Sample:
    """A buffered measurement ``(z, R)``; ``fused`` once it has been counted by the gate."""

    z: Arr
    R: Arr
    fused: bool = False


@dataclass
class StreamSpec:
    """Configuration of one stream: expected period and waiting time [s]."""

    period_s: float
    wait_s: float


@dataclass(frozen=True)
class Recovery:
    """Gate-rejection recovery (``docs/estimator.md``): once a stream in ``blocks`` has had every
    sample rejected for ``after_s`` [s], its error-state blocks ``blocks[name]`` are decorrelated
    and inflated to the innovation (:meth:`EKF.inflate_for`) and the sample is fused with the
    gate off (counted ``recovered``); ``after_s <= 0`` disables that. The streams of ``blocks``
    are the aiding ones: none accepted for ``coast_after_s`` [s] and the EKF is coasting."""

    after_s: float
    blocks: dict[str, tuple[str, ...]]
    coast_after_s: float = -1.0  # no sample of these streams accepted this long: EKF coasting


@dataclass
class _Stream:
    sensor: SensorModel
    timer: SensorTimer
    buffer: RingBuffer[Sample]
    y: Arr = field(default_factory=lambda: np.zeros(0))
    H: Arr = field(default_factory=lambda: np.zeros((0, 0)))
    rejected_since: int | None = None  # stamp of the first of the current run of rejections
    recover_idx: Arr = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    nis: float = math.nan  # NIS of the stream's last update in the latest epoch (NaN: none)


class ResourceManager:
    """Owns the EKF, the per-stream buffers and timers, and the saved states.

    Parameters
    ----------
    ekf
        Filter initialised at ``t0_ns`` (epoch 0).
    sensors
        Sensor models with their stream specs, fused in this order.
    commands
        Stream spec of the control commands.
    t0_ns, period_s, retention_s, capacity
        Initial epoch time, filter period, retention of saved states, buffer capacity.
    u0
        Command used until the first command sample.
    recovery
        Gate-rejection recovery policy (None: never).
    health
        Integrity monitor (``core/health.py``; None: none). Its status after every epoch is
        :attr:`health_status`; the owner of the manager acts on a requested reset.
    """

    def __init__(
        self,
        ekf: EKF,
        sensors: list[tuple[SensorModel, StreamSpec]],
        commands: StreamSpec,
        t0_ns: int,
        period_s: float,
        retention_s: float,
        capacity: int,
        u0: Arr,
        recovery: Recovery | None = None,
        health: HealthMonitor | None = None,
    ) -> None:
        if period_s <= 0 or retention_s < period_s:
            raise ValueError(
                f"ResourceManager: need 0 < period_s <= retention_s, got {period_s}, {retention_s}"
            )
        self.ekf = ekf
        self.t0_ns = int(t0_ns)
        self.period_ns = round(period_s * 1e9)
        self.dt = self.period_ns * 1e-9
        self.retention_ns = round(retention_s * 1e9)
        self._half = self.period_ns // 2
        self.k = 0
        self.u0 = np.array(u0, dtype=np.float64)
        self.recovery = recovery
        self.health = health
        self._n_guard = ekf.n_resets
        self._recover_ns = (
            -1 if recovery is None or recovery.after_s <= 0 else round(recovery.after_s * 1e9)
        )
        self._coast_ns = -1 if recovery is None else round(recovery.coast_after_s * 1e9)
        self._last_aid_ns = self.t0_ns
        self.lock = threading.RLock()
        self.history = StateHistory(
            self.retention_ns // self.period_ns + 2, ekf.platform.n_x, ekf.platform.n_dx
        )
        self.history.save(0, ekf.x, ekf.P)
        self.streams: dict[str, _Stream] = {}
        for sensor, spec in sensors:
            self.streams[sensor.name] = _Stream(
                sensor, self._timer(sensor.name, spec), RingBuffer(capacity)
            )
        self._cmd_timer = self._timer(COMMANDS, commands)
        self._cmd_vals: RingBuffer[Arr] = RingBuffer(capacity)
        self._cmd_pushes = 0  # invalidates the cache of _command
        self._cmd_cache: tuple[int, int, Arr] | None = None
        self._rebind(ekf.platform)
        self._rollback: int | None = None
        self.n_rollbacks = 0
        self.n_replayed_epochs = 0
        self.on_epoch: EpochCallback | None = None
        self.allow_recovery: RecoveryCheck | None = None  # None: every due recovery runs
        self.n_recovery_refused = 0  # due recoveries the check refused (first passes only)
        self._switch: tuple[int, SwitchFactory] | None = None
        #: load shedding: epochs per prediction, 1..MAX_SPAN (module doc); set by the owner
        self.span = 1
        self._spans: dict[int, int] = {}  # run epoch -> its span, for spans > 1
        self.n_shed_epochs = 0  # epochs skipped by load shedding (first passes only)
        self.switch_log: list[tuple[int, float]] = []  # (epoch, wall seconds) of each switch

    def _timer(self, name: str, spec: StreamSpec) -> SensorTimer:
        return SensorTimer(name, round(spec.period_s * 1e9), round(spec.wait_s * 1e9))

    def _rebind(self, platform: PlatformModel) -> None:
        for s in self.streams.values():
            s.sensor.bind(platform)
            s.y = np.zeros(s.sensor.dim)
            s.H = np.zeros((s.sensor.dim, platform.n_dx))
            s.recover_idx = self._recovery_indices(s.sensor.name, platform)

    def _recovery_indices(self, name: str, platform: PlatformModel) -> Arr:
        rec = self.recovery
        layout = getattr(platform, "layout", None)
        if rec is None or name not in rec.blocks or layout is None:
            return np.zeros(0, dtype=np.int64)
        idx = [np.arange(layout.sdx(b).start, layout.sdx(b).stop) for b in rec.blocks[name]]
        return np.concatenate(idx).astype(np.int64)

    # ----------------------------------------------------------------- time helpers
    @property
    def t_ns(self) -> int:
        """GPS time of the filter's current epoch [ns]."""
        return self.t0_ns + self.k * self.period_ns

    def epoch_of(self, t_ns: int) -> int:
        """Epoch whose time is nearest to ``t_ns``."""
        return (t_ns - self.t0_ns + self._half) // self.period_ns

    @property
    def reset_requested(self) -> bool:
        """The integrity monitor asks the owner to reset the filter (``core/health.py``)."""
        return self.health is not None and self.health.status.reset_requested

    @property
    def health_status(self) -> HealthStatus | None:
        """Health after the latest epoch (None without a monitor)."""
        return None if self.health is None else self.health.status

    def timer(self, name: str) -> SensorTimer:
        """The timer of a stream (``cc``: the commands)."""
        if name == COMMANDS:
            return self._cmd_timer
        s = self.streams.get(name)
        if s is None:
            raise KeyError(
                f"ResourceManager: unknown stream {name!r}; known: {sorted(self.streams)}"
            )
        return s.timer

    def set_wait(self, name: str, wait_ns: int) -> None:
        """Change how long the filter waits for a due sample of a stream [ns] (>= 0). Waiting
        changes no result (a sample that comes later is back-propagated exactly), only when the
        filter's epochs are final and how much is recomputed."""
        if wait_ns < 0:
            raise ValueError(
                f"ResourceManager.set_wait({name!r}): wait must be >= 0, got {wait_ns}"
            )
        self.timer(name).wait_ns = int(wait_ns)

    def stats(self) -> dict[str, TimerStats]:
        """Counters of every stream (sensors and ``cc``)."""
        out = {name: s.timer.stats for name, s in self.streams.items()}
        out[COMMANDS] = self._cmd_timer.stats
        return out

    # ----------------------------------------------------------------- input
    def push_measurement(self, name: str, t_ns: int, z: Arr, R: Arr) -> Push:
        """Buffer a measurement of stream ``name`` stamped ``t_ns``."""
        with self.lock:
            s = self.streams.get(name)
            if s is None:
                raise KeyError(
                    f"ResourceManager: unknown stream {name!r}; known: {sorted(self.streams)}"
                )
            return self._accept(s.timer, s.buffer, t_ns, self.epoch_of(t_ns), Sample(z, R))

    def push_command(self, t_ns: int, u: Arr) -> Push:
        """Buffer a control command stamped ``t_ns`` (GPS time)."""
        with self.lock:
            # a command at t_c is first used by the prediction that starts at the epoch >= t_c
            e = max(0, -((self.t0_ns - t_ns) // self.period_ns))  # ceil((t - t0) / period)
            u_arr = np.array(u, dtype=np.float64)
            self._cmd_pushes += 1
            # no prediction has used it yet when e == k: only e < k needs back-propagation
            return self._accept(self._cmd_timer, self._cmd_vals, t_ns, e, u_arr, late_if_before=1)

    def _accept(
        self,
        timer: SensorTimer,
        buf: RingBuffer[_V],
        t_ns: int,
        e: int,
        v: _V,
        late_if_before: int = 0,
    ) -> Push:
        st = timer.stats
        k_min = self.history.k_min if self.history.k_min is not None else 0
        if e <= self.k and e < k_min:
            st.too_old += 1
            return Push.TOO_OLD
        res = buf.push(t_ns, v)
        if res is Push.DUPLICATE:
            st.duplicate += 1
            return res
        if res is Push.TOO_OLD:
            st.too_old += 1
            return res
        if res is Push.OUT_OF_ORDER:
            st.out_of_order += 1
        timer.on_sample(t_ns)
        if e <= self.k - late_if_before:
            st.late += 1
            self._rollback = e if self._rollback is None else min(self._rollback, e)
        return res

    # ----------------------------------------------------------------- processing
    def step(self, now_ns: int) -> int:
        """Advance the filter as far as ``now_ns`` and the timers allow; returns epochs run."""
        with self.lock:
            if self._rollback is not None:
                self._back_propagate(self._rollback)
                self._rollback = None
            n = 0
            if self.t0_ns + (self.k + 1) * self.period_ns > now_ns:
                return 0  # next epoch not reached (the usual case between IMU samples)
            timers = [s.timer for s in self.streams.values()]
            while True:
                t_k = self.t_ns
                span = self.span
                if t_k + span * self.period_ns > now_ns:
                    break  # whole spans only (an overloaded filter is behind anyway)
                j = self.k + span
                due = t_k + (span + 1) * self.period_ns - self._half
                if self._must_wait(timers, due, now_ns):
                    break
                if self._cmd_timer.must_wait(t_k + 1, now_ns):
                    break
                self._epoch(j, replay=False, span=span)
                self.n_shed_epochs += span - 1
                n += 1
                if self.reset_requested:
                    break  # the owner resets the filter (core/health.py) before going on
                if self._switch is not None and self.t_ns >= self._switch[0]:
                    factory = self._switch[1]
                    self._switch = None
                    self.switch_now(factory)
            if n:
                self._trim()
            return n

    @staticmethod
    def _must_wait(timers: list[SensorTimer], due_ns: int, now_ns: int) -> bool:
        for tm in timers:  # noqa: SIM110 (a plain loop: no generator per epoch)
            if tm.must_wait(due_ns, now_ns):
                return True
        return False

    def _command(self, t_ns: int) -> Arr:
        """Command in force at ``t_ns``; the last lookup is cached until the next command push
        (each epoch asks twice for the same time: its update and the next prediction)."""
        c = self._cmd_cache
        if c is not None and c[0] == t_ns and c[1] == self._cmd_pushes:
            return c[2]
        last = self._cmd_vals.latest_at_or_before(t_ns)
        u = self.u0 if last is None else last[1]
        self._cmd_cache = (t_ns, self._cmd_pushes, u)
        return u

    def _epoch(self, j: int, replay: bool, span: int = 1) -> None:
        ekf = self.ekf
        t_prev = self.t0_ns + (j - span) * self.period_ns
        ekf.coasting = 0 <= self._coast_ns < t_prev - self._last_aid_ns
        ekf.predict(self._command(t_prev), span * self.dt)
        self.k = j
        if span > 1 or self._spans:
            self._record_span(j, span)
        self.history.save(j, ekf.x, ekf.P, self._aux_snapshot())
        self._fuse(j, span)
        self._check_health()
        if self.on_epoch is not None and not self.reset_requested:
            self.on_epoch(j, self, replay)  # an epoch that asks for a reset is not published

    def _record_span(self, j: int, span: int) -> None:
        """Remember run epoch ``j``'s span (forgetting spans of a grid a rollback undid)."""
        for i in range(j - span + 1, j + 1):
            self._spans.pop(i, None)
        if span > 1:
            self._spans[j] = span

    def span_of(self, j: int) -> int:
        """Span of run epoch ``j`` (1: an ordinary epoch, or not a run epoch)."""
        return self._spans.get(j, 1)

    def _run_epoch(self, e: int, k_max: int) -> tuple[int, int]:
        """The run epoch (at most ``k_max``) covering epoch ``e`` (``e`` itself unless load
        shedding skipped it), and its span."""
        if self._spans:
            for r in range(e, min(e + MAX_SPAN, k_max + 1)):
                n = self._spans.get(r)
                if n is not None and r - n < e:
                    return r, n
        return e, 1

    def _check_health(self) -> None:
        if self.health is None:
            return
        fired = self.ekf.n_resets != self._n_guard
        self._n_guard = self.ekf.n_resets
        self.health.check(self.t_ns, self.ekf.x, fired)

    # State outside x and P that an epoch changes (the aiding and rejection bookkeeping) is
    # saved with each saved state and restored with it, so a back-propagated epoch recomputes
    # exactly what the on-time run would have.
    def _aux_snapshot(self) -> tuple[Any, ...]:
        return (
            self._last_aid_ns,
            self.ekf.coasting,
            tuple(s.rejected_since for s in self.streams.values()),
            None if self.health is None else self.health.snapshot(),
        )

    def _restore_aux(self, snap: tuple[Any, ...] | None) -> None:
        if snap is None:
            return  # epoch 0: saved before the streams existed
        self._last_aid_ns, self.ekf.coasting, rejected, health = snap
        if self.health is not None and health is not None:
            self.health.restore(health)
        for s, r in zip(self.streams.values(), rejected, strict=True):
            s.rejected_since = r

    def _fuse(self, j: int, span: int = 1) -> None:
        lo = self.t0_ns + j * self.period_ns - self._half
        hi = lo + self.period_ns
        u = self._command(self.t0_ns + j * self.period_ns)
        for s in self.streams.values():
            s.nis = math.nan
            start = lo
            if span > 1:  # load shedding (module doc)
                span_lo = lo - (span - 1) * self.period_ns
                if s.timer.period_ns < span * self.period_ns:
                    self._shed(s, span_lo, lo)  # fast stream: the skipped epochs' samples
                else:
                    start = span_lo  # slow stream: every sample of the span
            for t, smp in s.buffer.between(start, hi):
                if self.health is not None and not self.health.admit(s.sensor.name, t, smp.z,
                                                                     smp.R):  # fmt: skip
                    s.timer.stats.withheld += int(not smp.fused)
                    smp.fused = True
                    continue
                r = self.ekf.update(s.sensor, smp.z, smp.R, u, s.y, s.H)
                s.nis = r.nis
                if self.health is not None:
                    self.health.on_update(s.sensor.name, t, r.accepted, r.nis, s.sensor.dim)
                recovered = False
                if r.accepted:
                    s.rejected_since = None
                    if len(s.recover_idx):
                        self._last_aid_ns = max(self._last_aid_ns, t)
                elif s.rejected_since is None:
                    s.rejected_since = t
                elif (
                    self._recover_ns >= 0
                    and len(s.recover_idx)
                    and (t - s.rejected_since >= self._recover_ns)
                    and self._recovery_allowed(s, t, smp)
                ):
                    self.ekf.inflate_for(s.recover_idx, s.y)
                    r = self.ekf.update(s.sensor, smp.z, smp.R, u, s.y, s.H, force=True)
                    recovered = r.accepted
                    if r.accepted:
                        s.rejected_since = None
                if r.accepted and self.health is not None and s.sensor.name == "gnss_pos":
                    self.health.on_fix(t, smp.z)
                if not smp.fused:
                    smp.fused = True
                    if math.isfinite(r.nis):
                        s.timer.stats.nis_dof_sum += r.nis / s.sensor.dim
                    if r.accepted:
                        s.timer.stats.accepted += 1
                        s.timer.stats.recovered += int(recovered)
                    else:
                        s.timer.stats.rejected += 1

    @staticmethod
    def _shed(s: _Stream, lo: int, hi: int) -> None:
        """Drop the samples of skipped epochs ``[lo, hi)`` of a fast stream (counted once)."""
        for _, smp in s.buffer.between(lo, hi):
            if not smp.fused:
                smp.fused = True
                s.timer.stats.shed += 1

    def _recovery_allowed(self, s: _Stream, t: int, smp: Sample) -> bool:
        if self.allow_recovery is None or self.allow_recovery(s.sensor.name, t, smp.z, smp.R):
            return True
        self.n_recovery_refused += int(not smp.fused)
        return False

    def _back_propagate(self, e: int) -> None:
        k_now = self.k
        k_min = self.history.k_min if self.history.k_min is not None else 0
        e, span = self._run_epoch(max(e, k_min), k_now)
        if e > k_now:
            return
        self._restore_aux(self.history.restore(e, self.ekf.x, self.ekf.P))
        self.ekf.mark_good()  # the guard's fallback is the restored prior, not a later state
        self._n_guard = self.ekf.n_resets
        self.k = e
        self._fuse(e, span)
        self._check_health()
        if self.on_epoch is not None and not self.reset_requested:
            self.on_epoch(e, self, True)
        self.n_rollbacks += 1
        j = e + 1
        while j <= k_now and not self.reset_requested:
            r, span = self._run_epoch(j, k_now)  # the same grid as the first pass
            self._epoch(r, replay=True, span=span)
            self.n_replayed_epochs += 1
            j = r + 1

    def _trim(self) -> None:
        t_old = self.t_ns - self.retention_ns - 2 * self.period_ns
        if self._spans and self.history.k_min is not None:
            k_min = self.history.k_min
            for r in [r for r in self._spans if r < k_min]:
                del self._spans[r]
        for s in self.streams.values():
            s.buffer.drop_older_than(t_old)
        # keep the command in force at t_old (nothing to drop while the second oldest is newer)
        cmd = self._cmd_vals
        if len(cmd) < 2 or cmd.t_at(1) > t_old:
            return
        last = cmd.latest_at_or_before(t_old)
        if last is not None:
            cmd.drop_older_than(last[0])

    # ----------------------------------------------------------------- state reduction
    def schedule_switch(self, at_ns: int, factory: SwitchFactory) -> None:
        """Switch layouts (:meth:`switch_now`) after the first epoch at or after ``at_ns``."""
        self._switch = (int(at_ns), factory)

    def cancel_switch(self) -> None:
        """Forget a scheduled switch."""
        self._switch = None

    def switch_now(self, factory: SwitchFactory) -> None:
        """Switch now to ``factory(x) -> (platform, converter)`` (e.g. on command)."""
        with self.lock:
            t0 = time.perf_counter()
            platform, convert = factory(self.ekf.x)
            self.switch_platform(platform, convert)
            self.switch_log.append((self.k, time.perf_counter() - t0))

    def switch_platform(self, platform: PlatformModel, convert: Converter) -> None:
        """Change the state layout (VDMNav Sec. IV-D): in a critical section, convert the current
        and every saved state with ``convert(x, P) -> (x', P')``, re-size the filter and the
        saved-state buffers, and re-bind every sensor to ``platform``."""
        with self.lock:
            x, P = convert(self.ekf.x, self.ekf.P)
            self.ekf.set_platform(platform, x, P)
            self.history.rebuild(platform.n_x, platform.n_dx, convert)
            self._rebind(platform)
            if self.health is not None:
                self.health.bind(platform)
