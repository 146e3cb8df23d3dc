"""GiiNav service: the conventional INS/GNSS filter on the graph, and the VDM hand-over.

Subscribes ``sensor/imu``, ``sensor/gnss/pos|vel``, ``sensor/airspeed``; publishes a
:class:`~shared.messages.NavSolution` on ``nav/giinav`` after every n-th IMU sample once aligned
(``--publish-every``, default 2 = 50 Hz at 100 Hz IMU), and once, when GiiNav's hand-over rule
holds (``ready_for_vdm``), the :class:`~shared.messages_init.VdmInit` on ``nav/giinav/init``,
also answered by a queryable on that key. Samples are applied exactly as the offline runner
applies them (``vdm_estimator.navigate``), so the hand-over state is the same.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import zenoh

from shared import keys
from shared.limits import OUT_OF_RANGE, load_limits
from shared.messages import Airspeed, GnssPos, GnssVel, ImuSample, Message, NavSolution, Status
from shared.messages_init import INIT_SUFFIX, VdmInit, empty_matrix
from shared.service import Service, ServiceConfig, encode
from vdm_estimator.config import PlatformConfig, load_platform_config, resolve_config_path
from vdm_estimator.giinav.config import GiiNavConfig, ImuNoise
from vdm_estimator.giinav.navigator import GUARD, IMU_GAP, GiiNav, GiiNavSolution, VdmInitialState
from vdm_estimator.sensor_sigma import GnssSigmas

log = logging.getLogger(__name__)

SUBSCRIBED: dict[str, type[Message]] = {
    keys.IMU: ImuSample,
    keys.GNSS_POS: GnssPos,
    keys.GNSS_VEL: GnssVel,
    keys.AIRSPEED: Airspeed,
}
DEFAULT_PUBLISH_EVERY = 2
#: the init queryable answers the airborne event's state this long after it [ns flight time]
EVENT_RECENT_NS = 2_000_000_000
#: a fresh hand-over state is encoded every this many IMU samples for the init queryable
FRESH_INIT_EVERY = 50


def giinav_config(platform: str = "tp2", imu: str = "stim318") -> GiiNavConfig:
    """GiiNav settings as the offline runner builds them: the platform's GNSS lever arm
    ``r_bG - r_bI`` [m, body] and the IMU noise class."""
    return _giinav_config(load_platform_config(platform), imu)


def _giinav_config(cfg: PlatformConfig, imu: str) -> GiiNavConfig:
    lever = tuple(g - i for g, i in zip(cfg.r_bG, cfg.r_bI, strict=True))
    noise = ImuNoise.low_cost_mems() if imu == "mems" else ImuNoise.stim318()
    return GiiNavConfig(imu=noise, lever_gnss=lever)  # type: ignore[arg-type]


def nav_solution(s: GiiNavSolution, source: str, gyro: Any = None) -> NavSolution:
    """A :class:`NavSolution` of a GiiNav solution: 1-sigma of pos (NED m), vel, att (rad);
    body rate = ``gyro`` (the latest gyro sample [rad/s]) minus the gyro bias (zeros without)."""
    sd = np.sqrt(np.diag(s.covariance))
    wind = s.wind_n if s.wind_n is not None else np.zeros(3)
    rate = np.zeros(3) if gyro is None else np.asarray(gyro, float) - np.asarray(s.bias_w)
    return NavSolution(
        t_ns=int(s.t_ns), source=source, lla=_v(s.lla), v_n=_v(s.v_n), q_nb=_v(s.q_nb),
        sigma_pos_ned=_v(sd[0:3]), sigma_vel_n=_v(sd[3:6]), sigma_att=_v(sd[6:9]),
        wind_n=_v(wind), n_state=int(s.covariance.shape[0]), mode="giinav", omega_b=_v(rate),
    )  # fmt: skip


def init_message(init: VdmInitialState, source: str) -> VdmInit:
    """The wire form of GiiNav's VDM initial state (absent optional parts empty)."""
    return VdmInit(
        t_ns=int(init.t_ns), source=source, lla=_v(init.lla), v_n=_v(init.v_n),
        q_nb=_v(init.q_nb), bias_f=_v(init.bias_f), bias_w=_v(init.bias_w),
        covariance=np.array(init.covariance, dtype=np.float64),
        wind_n=() if init.wind_n is None else _v(init.wind_n),
        wind_cov=empty_matrix() if init.wind_cov is None else np.array(init.wind_cov, float),
        omega_b=() if init.omega_b is None else _v(init.omega_b),
    )  # fmt: skip


def _v(a: Any) -> Any:
    return tuple(float(x) for x in np.asarray(a).reshape(-1))


class GiiNavService(Service):
    """A :class:`Service` running :class:`GiiNav` on the inbox samples."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig) -> None:
        super().__init__(session, config)
        platform = str(config.get("platform", "tp2"))
        cfg = load_platform_config(platform)
        self.gii = GiiNav(_giinav_config(cfg, str(config.get("imu", "stim318"))))
        self.sigmas = GnssSigmas(cfg)  # message sigma, else the config's
        self.pitot = cfg.sensors["airspeed"].enabled  # disabled: not fed to GiiNav
        self.limits = load_limits(resolve_config_path(platform))  # IMU full scale
        self.every = int(config.get("publish_every", DEFAULT_PUBLISH_EVERY))
        if self.every < 1:
            raise ValueError(f"giinav: publish_every must be >= 1, got {self.every}")
        self.n_imu = 0
        self.gyro: tuple[float, float, float] | None = None  # latest gyro sample [rad/s]
        self.init_bytes: bytes | None = None
        self.fresh_init_bytes: bytes | None = None
        for name in ("imu", "gnss_pos", "gnss_vel", "airspeed", "published"):
            self.counters[name] = 0
        self._init_q = session.declare_queryable(self.key(INIT_SUFFIX), self._on_init_query)
        self.subscribe_ordered("sensor", SUBSCRIBED)  # one subscriber: publish order kept

    def handle(self, key: str, payload: bytes) -> None:
        """Inbox handler: decode, apply to GiiNav, publish the solution / initial state."""
        suffix = keys.suffix_of(key)
        msg = self.decode(payload, key, SUBSCRIBED.get(suffix))
        if msg is None:
            return
        try:
            imu = self.apply(msg)
        except ValueError as exc:
            self.reject(OUT_OF_RANGE, key, f"{msg.KIND}: {exc}")
            return
        gii = self.gii
        if imu and gii.aligned and self.n_imu % self.every == 0:
            sol = nav_solution(gii.solution(), self.name, self.gyro)
            self.publish(keys.NAV_GIINAV, sol)
            self.counters["published"] += 1
        if imu and self.n_imu % FRESH_INIT_EVERY == 0 and gii.aligned and gii.ready_for_vdm():
            self.fresh_init_bytes = encode(init_message(gii.initial_state_for_vdm(), self.name))
        if self.init_bytes is None and gii.aligned and gii.ready_for_vdm():
            init = init_message(gii.initial_state_for_vdm(), self.name)
            self.init_bytes = encode(init)
            self.publisher(INIT_SUFFIX).put(self.init_bytes)
            self.metrics["init_t_ns"] = float(init.t_ns)
            log.info("VDM initial state published at t_ns=%d", init.t_ns)

    def apply(self, msg: Message) -> bool:
        """Apply one sample to GiiNav as the offline runner does; True for an IMU sample used."""
        gii = self.gii
        if isinstance(msg, ImuSample):
            if msg.t_ns <= gii._t_ns:  # GiiNav requires increasing IMU time (offline: skipped)
                self.count("late")
                return False
            gii.process_imu(msg.t_ns, np.array(msg.f_b), np.array(msg.omega_b))
            self.gyro = msg.omega_b
            self.n_imu += 1
            self.counters["imu"] += 1
            return True
        if isinstance(msg, GnssPos):
            gii.process_gnss_pos(msg.t_ns, np.array(msg.lla), self.sigmas.position(msg.sigma_ned))
            self.counters["gnss_pos"] += 1
        elif isinstance(msg, GnssVel):
            gii.process_gnss_vel(msg.t_ns, np.array(msg.v_n), self.sigmas.velocity(msg.sigma_n))
            self.counters["gnss_vel"] += 1
        elif isinstance(msg, Airspeed) and self.pitot:
            gii.process_airspeed(msg.t_ns, msg.tas_mps)
            self.counters["airspeed"] += 1
        return False

    def status(self) -> Status:
        """Status with GiiNav's gate rejections, rejection resets, too-old samples, duplicated
        GNSS fixes and re-alignments (after an IMU gap, by the numerical guard) folded in."""
        gii = getattr(self, "gii", None)  # status is first published by the base constructor
        if gii is not None:
            st = gii.stats.values()
            self.counters["gated"] = sum(s.rejected for s in st)
            self.counters["recovered"] = sum(s.recovered for s in st)
            self.counters["too_old"] = sum(s.too_old for s in st)
            self.counters["duplicate"] = gii.duplicates
            self.counters["realigned_gap"] = gii.resets[IMU_GAP]
            self.counters["guard_resets"] = gii.resets[GUARD]
        return super().status()

    def _on_init_query(self, query: zenoh.Query) -> None:
        # the hand-over state of the airborne event (what the offline runner starts from) while
        # the event is recent (a VDM query racing the event's put), else, or with ``?fresh=1``,
        # the freshest one (a restarted or health-reset VDM starts from the present)
        recent = self.gii._t_ns - int(self.metrics.get("init_t_ns", 0.0)) < EVENT_RECENT_NS
        fresh = query.parameters.get("fresh") == "1" or not recent
        data = (self.fresh_init_bytes if fresh else None) or self.init_bytes
        if data is not None:
            query.reply(self.key(INIT_SUFFIX), data)

    def close(self) -> None:
        """Undeclare the init queryable, then the base's declarations."""
        if not self.session.is_closed():
            self._init_q.undeclare()
        super().close()


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Run the GiiNav service until the stop event."""
    with GiiNavService(session, config) as svc:
        svc.run_forever(svc.handle)
