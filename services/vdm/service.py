"""VDM estimator service: owns the resource manager (buffers, timers, back-propagation, state
reduction) and publishes the VDM navigation solution at the filter rate.

- waits for GiiNav's :class:`~shared.messages_init.VdmInit` (subscription on
  ``nav/giinav/init`` and a query of GiiNav's queryable once a second), keeping the sensor and
  command samples meanwhile; then builds the filter with ``vdm_estimator.core.vdm.build_vdm``
  exactly as the offline runner does (:mod:`services.vdm.handover`);
- subscribes ``sensor/*`` (the streams the configuration fuses), ``autopilot/cc`` and
  ``cmd/reduce_state`` (any payload: switch to the reduced layout now);
- the filter's clock is flight time: the newest stamp of the zero-latency streams (IMU, baro,
  airspeed, rpm), so the result does not depend on the replay speed;
- every epoch the filter completes is published on ``nav/vdm`` (a ``NavSolution``: state,
  1-sigma of the pos/vel/att error blocks, ``n_state``, ``mode`` = ``full``/``reduced``);
  epochs recomputed by back-propagation go to ``nav/vdm/replay`` (the final solution of an
  epoch is its last sample on either key).
"""

from __future__ import annotations

import logging
import time
from collections import deque
from typing import Any

import numpy as np
import zenoh

from services.vdm.handover import Item, initial_state, split_at_handover
from shared import keys
from shared.messages import ControlCommand, Message, NavSolution, Status
from shared.messages_init import INIT_SUFFIX, VdmInit
from shared.service import Service, ServiceConfig
from vdm_estimator.config import PlatformConfig, load_platform_config
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.vdm import build_vdm, reduce_now
from vdm_estimator.navigate import STREAMS

log = logging.getLogger(__name__)

NAV_VDM_REPLAY = keys.NAV_VDM_REPLAY
CLOCK_STREAMS = (keys.IMU, keys.BARO, keys.AIRSPEED, keys.RPM)
PENDING_MAX = 200_000  # samples kept before the hand-over (~10 min of a 100 Hz IMU graph)
INIT_QUERY_PERIOD_S = 1.0


def nav_solution(rm: ResourceManager, k: int, source: str) -> NavSolution:
    """The filter's state at epoch ``k`` as a :class:`NavSolution` (1-sigma of the error-state
    blocks pos [m NED], vel [m/s], att [rad])."""
    pl = rm.ekf.platform
    lay = pl.layout  # type: ignore[attr-defined]
    x, sd = rm.ekf.x, np.sqrt(np.diag(rm.ekf.P))
    wind = x[lay.sx("wind")] if "wind" in lay.state_blocks else np.zeros(3)
    return NavSolution(
        t_ns=rm.t0_ns + k * rm.period_ns, source=source, lla=_v(x[lay.sx("pos")]),
        v_n=_v(x[lay.sx("vel")]), q_nb=_v(x[lay.sx("quat")]),
        sigma_pos_ned=_v(sd[lay.sdx("pos")]), sigma_vel_n=_v(sd[lay.sdx("vel")]),
        sigma_att=_v(sd[lay.sdx("att")]), wind_n=_v(wind), n_state=int(x.shape[0]),
        mode="reduced" if getattr(pl, "reduced", False) else "full",
    )  # fmt: skip


def _v(a: np.ndarray) -> Any:
    return tuple(float(v) for v in a)


class VdmService(Service):
    """A :class:`Service` owning the VDM :class:`ResourceManager`."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig) -> None:
        super().__init__(session, config)
        self.cfg: PlatformConfig = load_platform_config(str(config.get("platform", "tp2")))
        ra = config.get("reduce_after")
        self.reduce_after: float | None = None if ra is None else float(ra)
        self.replay_topic = bool(config.get("replay_topic", True))
        self.rm: ResourceManager | None = None
        self.init: VdmInit | None = None
        self.pending: deque[Item] = deque(maxlen=PENDING_MAX)
        self.now_ns = 0
        self._next_query = 0.0
        for name in ("epochs", "replayed", "published", "too_old", "duplicate", "missed",
                     "reduce_cmds", "n_state", "rollbacks"):  # fmt: skip
            self.counters[name] = 0
        for suffix in (*STREAMS, keys.CC, keys.CMD_REDUCE_STATE, INIT_SUFFIX):
            self.subscribe(suffix)

    # ---- inbox ---------------------------------------------------------------------------
    def handle(self, key: str, payload: bytes) -> None:
        """Inbox handler: commands, the initial state, sensor samples."""
        suffix = keys.suffix_of(key)
        if suffix == keys.CMD_REDUCE_STATE:
            self.counters["reduce_cmds"] += 1
            if self.rm is not None and reduce_now(self.rm):
                log.info("reduced state on command at epoch %d", self.rm.k)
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
            self.count("rejected")
            return
        if self.rm is None:
            self.pending.append((suffix, msg))
            self._try_build()
        else:
            self.feed(suffix, msg)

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
            return  # the offline runner also waits for the first command
        t = time.perf_counter()
        rm = build_vdm(self.cfg, initial_state(self.init), ho.u0, ho.omega_b, ho.tas, None,
                       self.reduce_after)  # fmt: skip
        rm.on_epoch = self._on_epoch
        self.rm = rm
        self.pending.clear()
        self.metrics["build_s"] = time.perf_counter() - t
        log.info("VDM filter built in %.2f s; feeding %d kept samples", time.perf_counter() - t,
                 len(ho.after))  # fmt: skip
        for suffix, msg in ho.after:
            self.feed(suffix, msg)

    def feed(self, suffix: str, msg: Message) -> None:
        """Push one sample into the resource manager and step it (as the offline runner)."""
        rm = self.rm
        assert rm is not None
        if isinstance(msg, ControlCommand):
            rm.push_command(msg.t_ns, np.array(msg.u, dtype=np.float64))
            return  # commands never complete an epoch alone
        if suffix not in STREAMS:
            return
        name = STREAMS[suffix]
        if name in rm.streams:
            try:
                z, R = rm.streams[name].sensor.measurement(msg)
            except (ValueError, TypeError) as exc:
                self.count("rejected")
                log.warning("vdm: rejected %s: %s", suffix, exc)
                return
            rm.push_measurement(name, msg.t_ns, z, R)
        if suffix in CLOCK_STREAMS:
            self.now_ns = max(self.now_ns, msg.t_ns)
        rm.step(self.now_ns)

    def _on_epoch(self, k: int, rm: ResourceManager, replay: bool) -> None:
        sol = nav_solution(rm, k, self.name)
        if replay:
            self.counters["replayed"] += 1
            if self.replay_topic:
                self.publish(NAV_VDM_REPLAY, sol)
            return
        self.counters["epochs"] += 1
        self.publish(keys.NAV_VDM, sol)
        self.counters["published"] += 1

    # ---- init query, status ------------------------------------------------------------------
    def tick(self) -> None:
        """Between spins: ask GiiNav's queryable for the initial state until it is known."""
        if self.init is not None or time.monotonic() < self._next_query:
            return
        self._next_query = time.monotonic() + INIT_QUERY_PERIOD_S
        for reply in self.session.get(self.key(INIT_SUFFIX), timeout=0.2):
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
            self.counters["n_state"] = int(rm.ekf.x.shape[0])
            self.counters["rollbacks"] = int(rm.n_rollbacks)
        self.metrics["pending"] = float(len(getattr(self, "pending", ())))
        return super().status()


def _matches_stream(suffix: str, msg: Message) -> bool:
    """Whether a sensor message is the type its key carries (e.g. ``imu`` on ``sensor/imu``)."""
    return STREAMS[suffix] == msg.KIND


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Run the VDM estimator until the stop event."""
    with VdmService(session, config) as svc:
        svc.run_forever(svc.handle, svc.tick)
