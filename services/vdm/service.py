"""VDM estimator service: owns the resource manager (buffers, timers, back-propagation, state
reduction) and publishes the VDM navigation solution at the filter rate.

- waits for GiiNav's :class:`~shared.messages_init.VdmInit` (subscription on
  ``nav/giinav/init`` and a query of GiiNav's queryable once a second), keeping the sensor and
  command samples meanwhile; then builds the filter with ``vdm_estimator.core.vdm.build_vdm``
  exactly as the offline runner does (:mod:`services.vdm.handover`);
- subscribes ``sensor/*`` (the streams the configuration fuses), ``autopilot/cc`` and
  ``cmd/reduce_state`` (a :class:`~shared.messages.ReduceStateCommand`: switch to the reduced
  layout now; answered on ``ack/vdm``, anything else rejected and counted,
  :mod:`shared.commands`);
- the gate-rejection recovery force-fuses GNSS only when GiiNav's solution (``nav/giinav``,
  subscribed) agrees with the fix (:mod:`services.vdm.recovery_check`); status counters
  ``recovered`` (resets done, logged), ``recovery_refused``, ``recovery_no_giinav``;
- the filter's clock is flight time: the newest stamp of the zero-latency streams (IMU, baro,
  airspeed, rpm), so the result does not depend on the replay speed;
- latency (option ``latency``, :mod:`services.vdm.output`): ``predict`` (default) publishes
  every epoch on ``nav/vdm`` as soon as the zero-latency streams reach it, from a copy of the
  filter predicted ahead (:mod:`services.vdm.predictor`), while the filter itself waits for
  GNSS as in the offline runner and sends its final epochs to ``nav/vdm/replay``;
  ``rollback`` sets the GNSS timers' waiting time to 0 (a modified copy of the typed config;
  ``gnss_wait_s`` overrides it): the filter passes epochs at once and the core back-propagates
  each late GNSS sample; ``wait``: only the filter's epochs (up to ``wait_s`` late);
- predicting ahead is for a service that has caught up: while samples wait in the inbox
  (a backlog after the hand-over, a CPU shared with other processes) the predicted epochs
  would be late anyway, so the predictor is skipped (``predict_skipped``) and the filter's
  own epochs go out on ``nav/vdm``; it resumes when the inbox is empty. Measured on rtf15 at
  4x on 2 cores shared by 8 processes: the predictor was 40 % of the VDM's work and the VDM
  fell behind by 100 000 samples;
- each command and GNSS stream's waiting time follows its measured lateness
  (:mod:`services.vdm.arrival`): a wait shorter than the time-sync hop made every command late
  and back-propagated (17 a second at 4x, a quarter of the VDM's time);
- samples are pushed as they are decoded and the filter is stepped once per burst (when the
  inbox is empty, or every ``MAX_BATCH`` samples): a service that falls behind then pushes the
  late GNSS samples before their epochs run, and does not back-propagate them; a GNSS sample
  whose epoch has passed is back-propagated right after the next epoch is published (pos and
  vel together), in the gap before the following IMU sample;
- under overload the filter sheds whole epochs by design (:mod:`services.vdm.shed`): from the
  inbox backlog it runs every 2nd, 4th or 8th epoch, dropping the skipped epochs' commands and
  IMU whole (never the IMU of an epoch it predicts; every GNSS fix is kept); such epochs carry
  the ``overload`` health bit, and ``shed_epochs``, ``shed_samples`` and the metric ``span``
  are in the status;
- every epoch goes once on ``nav/vdm`` (a ``NavSolution``: state, 1-sigma of the pos/vel/att
  error blocks, ``n_state``, ``mode`` = ``full``/``reduced``), predicted or the filter's;
  the filter's epochs that were predicted first, and epochs recomputed by back-propagation,
  go to ``nav/vdm/replay`` (the final solution of an epoch is its last sample on either key).
"""

from __future__ import annotations

import logging
import time
from collections import deque

import numpy as np
import zenoh

from services.vdm.arrival import ArrivalLatency
from services.vdm.handover import Item, initial_state, split_at_handover
from services.vdm.output import (
    DEFAULT_LATENCY,
    GNSS_STREAMS,
    LATENCY_MODES,
    nav_solution,
    with_gnss_wait,
)
from services.vdm.predictor import Predictor
from services.vdm.recovery_check import GiiNavAgreement
from services.vdm.shed import ShedPolicy
from shared import keys
from shared.commands import receive
from shared.limits import load_limits
from shared.messages import ControlCommand, Message, NavSolution, Status
from shared.messages_init import INIT_SUFFIX, VdmInit
from shared.service import MALFORMED, WRONG_KIND, Service, ServiceConfig
from vdm_estimator.config import PlatformConfig, load_platform_config
from vdm_estimator.config_model import check_model
from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.health import OVERLOAD, flag_names
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.vdm import build_vdm, reduce_now, reset_vdm
from vdm_estimator.navigate import STREAMS

log = logging.getLogger(__name__)

NAV_VDM_REPLAY = keys.NAV_VDM_REPLAY
CLOCK_STREAMS = (keys.IMU, keys.BARO, keys.AIRSPEED, keys.RPM)
#: streams whose waiting time follows their measured lateness (services.vdm.arrival); not in
#: ``rollback`` mode, whose GNSS timers never wait by design
ADAPTIVE_WAIT = ("cc", "gnss_pos", "gnss_vel")
PENDING_MAX = 200_000  # samples kept before the hand-over (~10 min of a 100 Hz IMU graph)
INIT_QUERY_PERIOD_S = 1.0
HOLD_MAX_S = 0.05  # a late GNSS sample waits at most this long [s wall] for the next epoch


class VdmService(Service):
    """A :class:`Service` owning the VDM :class:`ResourceManager`."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig) -> None:
        super().__init__(session, config)
        cfg = check_model(load_platform_config(str(config.get("platform", "tp2"))))
        self.latency = str(config.get("latency", DEFAULT_LATENCY))
        if self.latency not in LATENCY_MODES:
            raise ValueError(f"vdm: latency must be one of {LATENCY_MODES}, got {self.latency!r}")
        wait = config.get("gnss_wait_s", 0.0 if self.latency == "rollback" else None)
        self.cfg: PlatformConfig = with_gnss_wait(cfg, None if wait is None else float(wait))
        self.limits = load_limits(cfg.path)  # IMU full scale, number of actuators
        self.pred: Predictor | None = None
        self.published_k = -1  # newest epoch published on nav/vdm
        ra = config.get("reduce_after")
        self.reduce_after: float | None = None if ra is None else float(ra)
        self.replay_topic = bool(config.get("replay_topic", True))
        self.rm: ResourceManager | None = None
        self.retired: ResourceManager | None = None  # the filter a health reset replaced
        self.init: VdmInit | None = None
        self.pending: deque[Item] = deque(maxlen=PENDING_MAX)
        self.now_ns = 0
        self._next_query = 0.0
        self._want_fresh = False  # ask for the hand-over event's state, else the freshest
        self.held: list[tuple[str, int, np.ndarray, np.ndarray]] = []  # GNSS (name, t_ns, z, R)
        self.arrival: dict[str, ArrivalLatency] = {}  # per ADAPTIVE_WAIT stream, once built
        self._held_since: float | None = None
        self.shed = ShedPolicy(self.inbox_size)
        for name in ("epochs", "replayed", "published", "too_old", "duplicate", "missed",
                     "reduce_cmds", "n_state", "rollbacks", "predicted", "gated",
                     "recovered", "health_resets", "stale_init", "withheld", "shed_epochs",
                     "shed_samples"):  # fmt: skip
            self.counters[name] = 0
        self.streams = used_streams(self.cfg)
        self.subscribe_ordered("sensor", self.streams)  # one subscriber: publish order kept
        self.agreement = GiiNavAgreement()
        for name in ("recovered", "recovery_refused", "recovery_no_giinav"):
            self.counters[name] = 0
        for suffix in (keys.CC, keys.CMD_REDUCE_STATE, INIT_SUFFIX, keys.NAV_GIINAV):
            self.subscribe(suffix)

    # ---- inbox ---------------------------------------------------------------------------
    def handle(self, key: str, payload: bytes) -> None:
        """Inbox handler: commands, the initial state, sensor samples."""
        suffix = keys.suffix_of(key)
        if suffix == keys.CMD_REDUCE_STATE:
            receive(self, key, payload, self.on_reduce)
            return
        if suffix == keys.NAV_GIINAV:
            sol = self.decode(payload, key, NavSolution)
            if isinstance(sol, NavSolution):
                self.agreement.add(sol)
            return
        if suffix == INIT_SUFFIX:
            init = self.decode(payload, key, VdmInit)
            if isinstance(init, VdmInit):
                self.on_init(init)
            return
        want = ControlCommand if suffix == keys.CC else None
        msg = self.decode(payload, key, want)
        if msg is None:
            return
        if suffix in STREAMS and not _matches_stream(suffix, msg):
            self.reject(WRONG_KIND, key, f"{msg.KIND} on {suffix}")
            return
        if self.rm is None:
            self.pending.append((suffix, msg))
            self.query_init()  # (a busy inbox starves tick(): a restarted VDM asks from here)
            self._try_build()
        else:
            self.feed(suffix, msg)

    def on_reduce(self, cmd: Message) -> str | None:
        """``cmd/reduce_state``: reduce now (None: obeyed; else why not)."""
        if self.rm is None:
            return "the filter is not built yet"
        self.counters["reduce_cmds"] += 1
        if not reduce_now(self.rm):
            return "already reduced"
        log.info("reduced state on command from %s at epoch %d", cmd.source, self.rm.k)
        return None

    def on_init(self, init: VdmInit) -> None:
        """GiiNav's initial state: build the filter (once)."""
        if self.init is None:
            self.init = init
            log.info("VDM initial state received (t_ns=%d)", init.t_ns)
            self._try_build()

    def _try_build(self) -> None:
        if self.init is None or self.rm is not None:
            return
        ho = split_at_handover(list(self.pending), self.init.t_ns)
        if ho.u0 is None:
            first = self.pending[0][1].t_ns if self.pending else None
            if first is not None and (
                self.init.t_ns < first
                or any(isinstance(m, ControlCommand) for _, m in self.pending)
            ):
                # a (re)started VDM got a hand-over state older than everything it has kept, or
                # than every command it has (GiiNav lags, or its last fresh state is from before
                # this start; no command stamped before it will come): ask again
                log.info("VDM initial state (t_ns=%d) older than the first kept sample (t_ns=%d)"
                         " or command: asking GiiNav for a fresher one", self.init.t_ns,
                         first)  # fmt: skip
                self.count("stale_init")
                self.init = None
                self._want_fresh, self._next_query = True, 0.0  # ask for the freshest at once
            return  # the offline runner also waits for the first command
        t = time.perf_counter()
        nav = initial_state(self.init)
        if self.retired is not None:  # health reset: carry the wind over (core.vdm.reset_vdm)
            rm = reset_vdm(self.retired, self.cfg, nav, ho.u0, ho.omega_b, ho.tas, None,
                           self.reduce_after, ho.baro_h)  # fmt: skip
            self.retired = None
        else:
            rm = build_vdm(self.cfg, nav, ho.u0, ho.omega_b, ho.tas, None, self.reduce_after,
                           baro_h=ho.baro_h)  # fmt: skip
        rm.on_epoch = self._on_epoch
        rm.allow_recovery = self.agreement
        self.rm = rm
        if self.latency != "rollback":
            self.arrival = {n: ArrivalLatency(rm.timer(n).wait_ns)
                            for n in ADAPTIVE_WAIT if n == "cc" or n in rm.streams}  # fmt: skip
        self.pred = Predictor(rm) if self.latency == "predict" else None
        self.pending.clear()
        self.metrics["build_s"] = time.perf_counter() - t
        log.info("VDM filter built in %.2f s; feeding %d kept samples", time.perf_counter() - t,
                 len(ho.after))  # fmt: skip
        for suffix, msg in ho.after:
            self.feed(suffix, msg)
        self.flush()

    def feed(self, suffix: str, msg: Message) -> None:
        """Push one sample into the resource manager (:meth:`flush` steps it)."""
        rm = self.rm
        assert rm is not None
        if isinstance(msg, ControlCommand):
            self._lateness("cc", msg.t_ns)
            u = np.array(msg.u, dtype=np.float64)
            rm.push_command(msg.t_ns, u)
            if self.pred is not None:
                self.pred.add_command(msg.t_ns, u)
            return  # commands never complete an epoch alone
        if suffix not in STREAMS:
            return
        name = STREAMS[suffix]
        if name in rm.streams:
            try:
                z, R = rm.streams[name].sensor.measurement(msg)
            except (ValueError, TypeError) as exc:
                self.reject(MALFORMED, suffix, str(exc))
                return
            if name in GNSS_STREAMS:
                self._lateness(name, msg.t_ns)
                self.held.append((name, msg.t_ns, z, R))
            else:
                rm.push_measurement(name, msg.t_ns, z, R)
                if self.pred is not None:
                    self.pred.add_measurement(name, msg.t_ns, z, R)
        if suffix in CLOCK_STREAMS:
            self.now_ns = max(self.now_ns, msg.t_ns)

    def _lateness(self, name: str, t_ns: int) -> None:
        """Track how late ``name`` arrives; adapt its timer's wait (services.vdm.arrival)."""
        tracker = self.arrival.get(name)
        if tracker is None or self.rm is None or not self.now_ns:
            return
        wait = tracker.add(self.now_ns - t_ns)
        if wait is not None:
            self.rm.set_wait(name, wait)
            self.metrics[f"wait_{name}_ms"] = wait * 1e-6

    def flush(self) -> None:
        """After a burst of samples: advance the filter to the flight clock.

        GNSS samples are pushed first if their epoch is still ahead (fused in the first pass,
        no back-propagation); late ones are pushed after an epoch has been published, so their
        back-propagation runs in the gap before the next IMU sample rather than delaying it."""
        rm = self.rm
        if rm is None:
            return
        late = []
        for item in self.held:
            if rm.epoch_of(item[1]) > rm.k:
                rm.push_measurement(*item)
            else:
                late.append(item)
        self.held = late
        rm.span = self.shed.update(self.backlog())
        if rm.step(self.now_ns) and late:
            self.push_held()
        if self._health_reset(rm):
            return
        if self.pred is not None and self.backlog() == 0:
            newest = (self.now_ns - rm.t0_ns) // rm.period_ns  # epochs t_j <= now
            self.pred.run(newest, self._on_predicted)
        elif self.pred is not None:
            self.count("predict_skipped")  # behind: the filter's own epochs go out

    def _health_reset(self, rm: ResourceManager) -> bool:
        """The integrity monitor asks for a reset (``core/health.py``): drop the filter and
        build a new one from a fresh GiiNav hand-over (queried at once), as at the start."""
        hs = rm.health_status
        if hs is None or not hs.reset_requested:
            return False
        self.counters["health_resets"] += 1
        log.warning("VDM unhealthy (%s) at t_ns=%d: reset from a fresh GiiNav hand-over",
                    ", ".join(flag_names(hs.flags)), rm.t_ns)  # fmt: skip
        self.retired, self.rm, self.init, self.pred = rm, None, None, None
        self.held = []
        self._next_query, self._want_fresh = 0.0, True
        return True

    def push_held(self) -> None:
        """Push the held (late) GNSS samples and back-propagate them now."""
        rm = self.rm
        if rm is not None and self.held:
            for item in self.held:
                rm.push_measurement(*item)
            self.held = []
            self._held_since = None
            rm.step(self.now_ns)

    def _on_epoch(self, k: int, rm: ResourceManager, replay: bool) -> None:
        """The filter completed epoch ``k``: on ``nav/vdm`` if no prediction of it went out
        there, else (and for back-propagated epochs) on ``nav/vdm/replay``."""
        hs = rm.health_status
        flags = 0 if hs is None else hs.flags
        if rm.span_of(k) > 1:
            flags |= OVERLOAD  # run with load shedding (services.vdm.shed)
        sol = nav_solution(rm.ekf, rm.t0_ns + k * rm.period_ns, self.name, flags,
                           self.counters["health_resets"])  # fmt: skip
        if not replay:
            self.counters["epochs"] += 1
        if replay or k <= self.published_k:
            self.counters["replayed"] += 1
            if self.replay_topic:
                self.publish(NAV_VDM_REPLAY, sol)
            return
        self.publish(keys.NAV_VDM, sol)
        self.published_k = k
        self.counters["published"] += 1

    def _on_predicted(self, k: int, ekf: EKF) -> None:
        """A predicted epoch ahead of the filter: on ``nav/vdm`` at once."""
        if k <= self.published_k:
            return
        rm = self.rm
        assert rm is not None
        hs = rm.health_status
        flags = 0 if hs is None else hs.flags
        sol = nav_solution(ekf, rm.t0_ns + k * rm.period_ns, self.name, flags,
                           self.counters["health_resets"])  # fmt: skip
        self.publish(keys.NAV_VDM, sol)
        self.published_k = k
        self.counters["published"] += 1
        self.counters["predicted"] += 1

    # ---- init query, status ------------------------------------------------------------------
    def tick(self) -> None:
        """Between spins: late GNSS samples held for more than ``HOLD_MAX_S`` are pushed (no
        epoch followed them); GiiNav's queryable is asked for the initial state until known."""
        if self.held:
            now = time.monotonic()
            self._held_since = self._held_since or now
            if now - self._held_since >= HOLD_MAX_S:
                self.push_held()
        self.query_init()

    def query_init(self) -> None:
        """Ask GiiNav's queryable for the initial state, at most once per
        ``INIT_QUERY_PERIOD_S``, until known: a VDM started or restarted after GiiNav published
        it starts from there. First the airborne event's state (the offline runner's hand-over,
        so a reply racing GiiNav's put agrees with it); the freshest one once that proved older
        than everything kept, and after a health reset."""
        if self.init is not None or time.monotonic() < self._next_query:
            return
        self._next_query = time.monotonic() + INIT_QUERY_PERIOD_S
        selector = self.key(INIT_SUFFIX) + ("?fresh=1" if self._want_fresh else "")
        for reply in self.session.get(selector, timeout=0.2):
            if reply.ok is not None:
                init = self.decode(reply.ok.payload.to_bytes(), "init query", VdmInit)
                if isinstance(init, VdmInit):
                    self.on_init(init)

    def status(self) -> Status:
        """Status with the resource manager's counters folded in."""
        rm = getattr(self, "rm", None)  # status is first published by the base constructor
        if rm is not None:
            st = rm.stats().values()
            self.counters["late"] = sum(s.late for s in st)
            self.counters["too_old"] = sum(s.too_old for s in st)
            self.counters["duplicate"] = sum(s.duplicate for s in st)
            self.counters["missed"] = sum(s.missed for s in st)
            self.counters["gated"] = sum(s.rejected for s in st)  # innovation-gate rejections
            self.counters["recovered"] = sum(s.recovered for s in st)  # rejection resets
            self.counters["withheld"] = sum(s.withheld for s in st)  # pitot samples not validated
            self.counters["n_state"] = int(rm.ekf.x.shape[0])
            self.counters["rollbacks"] = int(rm.n_rollbacks)
            self.counters["shed_epochs"] = int(rm.n_shed_epochs)
            self.counters["shed_samples"] = sum(s.shed for s in st)
            self.metrics["span"] = float(rm.span)
            recovered = sum(s.recovered for s in st)
            if recovered > self.counters["recovered"]:
                log.warning("VDM position/velocity reset by the GNSS rejection recovery "
                            "(GiiNav agreed): %d so far", recovered)  # fmt: skip
            self.counters["recovered"] = recovered
            self.counters["recovery_refused"] = self.agreement.refused["disagrees"]
            self.counters["recovery_no_giinav"] = self.agreement.refused["no_giinav"]
        self.metrics["pending"] = float(len(getattr(self, "pending", ())))
        return super().status()


def used_streams(cfg: PlatformConfig) -> tuple[str, ...]:
    """Sensor keys the service needs: the enabled streams and the IMU (clock, hand-over); a
    sensor disabled in the config is not subscribed (not fused, not used at the hand-over)."""
    names = {n for n, c in cfg.sensors.items() if c.enabled} | {"imu"}
    return tuple(k for k, n in STREAMS.items() if n in names)


def _matches_stream(suffix: str, msg: Message) -> bool:
    """Whether a sensor message is the type its key carries (e.g. ``imu`` on ``sensor/imu``)."""
    return STREAMS[suffix] == msg.KIND


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Run the VDM estimator until the stop event."""
    with VdmService(session, config) as svc:
        svc.run_forever(svc.handle, svc.tick, svc.flush)
