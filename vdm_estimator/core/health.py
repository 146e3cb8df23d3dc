"""Integrity monitor of the VDM filter (issue "A VDM estimator that never loses the aircraft").

PX4 EKF2 / ArduPilot EKF3 practice, applied to the VDM: every epoch the monitor checks

- **physical plausibility** of the state (every ``every`` epochs): airspeed within
  ``[airspeed_min, airspeed_max]``, ``|alpha| <= alpha_max``, ``|beta| <= beta_max``, body rate
  ``|omega| <= rate_max``, every coefficient within ``coef_sigmas`` a-priori sigmas of its
  a-priori value;
- **innovation statistics**: an exponential moving average (time constant ``window_s``) of the
  IMU's normalised innovation squared per degree of freedom and of its gate-rejection fraction;
  the same for each complementary sensor (pitot, baro, RPM), whose flag is advisory (a faulty
  aiding sensor is reported in the solution, it does not reset the filter);
- **pitot scale**: an independent wind / scale-factor filter on GNSS velocity and the pitot
  (``core/pitot_check.py``) flags a pitot whose scale is off by more than ``pitot_scale_max``
  (a 3 m/s bias at 23 m/s is 13 %); advisory (no reset); the VDM fuses the pitot only while
  the check has validated it (:meth:`HealthMonitor.admit`);
- **position bound**: the distance from the last accepted GNSS fix must stay below
  ``bound_m + bound_speed * (t - t_fix)`` (10 km + 50 m/s x the time without fixes);
- **numerical health**: the EKF's non-finite guard fired;
- **run-away** (every epoch, cheap): airspeed or body rate beyond ``RUNAWAY_FACTOR`` times its
  limit, i.e. the dynamics are diverging; a reset is requested at once, and the resource
  manager stops at that epoch without publishing it, so a diverging state never goes out.

Each failed check sets a bit of :attr:`HealthStatus.flags` (:data:`FLAGS`). The filter is
*unhealthy* while any bit is set; a **reset** is requested once it has been unhealthy for
``reset_after_s``, or at once for the position bound and the numerical guard. The owner of the
filter (the offline runner, the VDM service) resets it in the air from the conventional filter,
as at the hand-over, and counts it.

The monitor's state is a small tuple (:meth:`HealthMonitor.snapshot`) that the resource manager
saves with every saved state, so back-propagation recomputes the same health as the on-time run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared import earth
from shared.rotations import quat_to_dcm
from vdm_estimator.core.model import Arr
from vdm_estimator.core.pitot_check import PitotCheck, PitotCheckConfig

#: flag bits of :attr:`HealthStatus.flags`
(AIRSPEED, AIR_ANGLES, BODY_RATE, COEFFICIENTS, IMU_INNOVATION, POSITION_BOUND, NUMERIC,
 RUNAWAY, AIDING_INNOVATION, PITOT_SCALE, OVERLOAD) = (1 << i for i in range(11))  # fmt: skip
FLAGS = {
    "airspeed": AIRSPEED,
    "air_angles": AIR_ANGLES,
    "body_rate": BODY_RATE,
    "coefficients": COEFFICIENTS,
    "imu_innovation": IMU_INNOVATION,
    "position_bound": POSITION_BOUND,
    "numeric": NUMERIC,
    "runaway": RUNAWAY,
    "aiding_innovation": AIDING_INNOVATION,
    "pitot_scale": PITOT_SCALE,
    "overload": OVERLOAD,  # set by the owner, not the monitor: an epoch run with load shedding
}
#: flags that count toward a reset; advisory: a faulty aiding sensor (its innovations, or a pitot
#: scale factor beyond ``pitot_scale_max``: ``core/pitot_check.py``), coefficients far from
#: their priors (measured: a reset for it on rtf15 before the outage threw away 220 s of
#: calibration, 394 -> 655 m; the run-away, bound and innovation checks catch a diverging model),
#: and an overloaded filter shedding epochs (``core/manager.py``, ``services/vdm/shed.py``)
ADVISORY = AIDING_INNOVATION | COEFFICIENTS | PITOT_SCALE | OVERLOAD
RESET_FLAGS = sum(FLAGS.values()) & ~ADVISORY
#: complementary sensors whose innovations are watched (GNSS innovations after an outage are
#: expected to be large: the recovery policy handles those)
AIDING = ("airspeed", "baro", "rpm")
#: flags that request a reset at once (the solution is already unusable)
IMMEDIATE = POSITION_BOUND | NUMERIC | RUNAWAY
#: a run-away: airspeed or body rate beyond this multiple of its limit (checked every epoch)
RUNAWAY_FACTOR = 2.0


def flag_names(flags: int) -> list[str]:
    """Names of the bits set in ``flags``."""
    return [n for n, b in FLAGS.items() if flags & b]


@dataclass(frozen=True)
class HealthLimits:
    """Limits of the monitor (``filter.health`` in the platform YAML; SI units, rad)."""

    airspeed_min: float = 5.0
    airspeed_max: float = 80.0
    alpha_max: float = 0.6
    beta_max: float = 0.5
    rate_max: float = 6.0
    coef_sigmas: float = 10.0
    imu_nis_max: float = 25.0  # windowed mean NIS per degree of freedom (IMU and aiding)
    imu_reject_max: float = 0.5  # windowed gate-rejection fraction (IMU and aiding)
    window_s: float = 2.0
    bound_m: float = 10_000.0
    bound_speed: float = 50.0
    reset_after_s: float = 1.0
    every: int = 5  # plausibility checked every n-th epoch
    pitot_scale_max: float = 0.06  # |pitot scale-factor error| (3 sigma of a 2 % pitot)


@dataclass
class HealthStatus:
    """Current health: flag bits, unhealthy since (ns, None: healthy), reset requested."""

    flags: int = 0
    unhealthy_since_ns: int | None = None
    reset_requested: bool = False

    @property
    def healthy(self) -> bool:
        return self.flags == 0


class HealthMonitor:
    """Checks one VDM filter; see the module docstring."""

    def __init__(self, limits: HealthLimits, platform: object) -> None:
        self.limits = limits
        self.status = HealthStatus()
        self._imu_nis = 0.0
        self._imu_rej = 0.0
        self._t_imu: int | None = None
        #: per aiding sensor: (EMA of NIS per dof, EMA of the rejection fraction, last stamp)
        self._aid: dict[str, tuple[float, float, int]] = {}
        self._fix: tuple[int, float, float] | None = None  # t_ns, lat, lon of the last fix
        self._n_epoch = 0
        self._plaus = 0
        self.pitot = PitotCheck(PitotCheckConfig(limit=limits.pitot_scale_max))
        self.bind(platform)

    def bind(self, platform: object) -> None:
        """Use ``platform``'s layout (after a state reduction)."""
        lay = platform.layout  # type: ignore[attr-defined]
        self._pos = lay.sx("pos")
        self._vel = lay.sx("vel")
        self._quat = lay.sx("quat")
        self._om = lay.sx("omega")
        self._wind = lay.sx("wind")
        self._coef: slice | None = None
        if "coef" in lay.state_blocks:
            cfg = platform.cfg  # type: ignore[attr-defined]
            prior = {c.name: c for c in cfg.coefficients}
            names = platform.model.coef_names  # type: ignore[attr-defined]
            self._coef = lay.sx("coef")
            self._c0 = np.array([prior[n].value for n in names])
            self._cs = np.array([max(prior[n].sigma, 1e-9) for n in names])

    # ------------------------------------------------------------------ inputs
    def on_update(self, sensor: str, t_ns: int, accepted: bool, nis: float, dim: int) -> None:
        """One update of ``sensor`` at ``t_ns``: feeds the innovation statistics."""
        v = min(nis / dim, 1e6) if math.isfinite(nis) else 1e6
        if sensor == "imu":
            a = self._weight(self._t_imu, t_ns)
            self._t_imu = t_ns
            self._imu_nis += a * (v - self._imu_nis)
            self._imu_rej += a * (float(not accepted) - self._imu_rej)
        elif sensor in AIDING:
            m, r, t = self._aid.get(sensor, (0.0, 0.0, -1))
            a = self._weight(None if t < 0 else t, t_ns)
            self._aid[sensor] = (m + a * (v - m), r + a * (float(not accepted) - r), t_ns)

    def admit(self, sensor: str, t_ns: int, z: Arr, R: Arr) -> bool:
        """A measurement about to be fused (GNSS velocity and pitot feed the pitot check): may
        it be? The pitot only while its scale check has it validated (converged and inside the
        limit; the manager counts it ``withheld`` otherwise); every other sensor, yes."""
        if sensor == "gnss_vel":
            self.pitot.on_gnss_velocity(t_ns, z)
        elif sensor == "airspeed":
            self.pitot.on_airspeed(t_ns, float(z[0]), math.sqrt(max(float(R[0, 0]), 0.0)))
            return self.pitot.validated()
        return True

    def _weight(self, t_prev: int | None, t_ns: int) -> float:
        dt = 0.01 if t_prev is None else max((t_ns - t_prev) * 1e-9, 0.0)
        return min(1.0, dt / self.limits.window_s)

    def on_fix(self, t_ns: int, lla: Arr) -> None:
        """An accepted GNSS position fix (antenna ``lla``)."""
        self._fix = (t_ns, float(lla[0]), float(lla[1]))

    # ------------------------------------------------------------------ check
    def check(self, t_ns: int, x: Arr, guard_fired: bool) -> HealthStatus:
        """Evaluate the health at epoch ``t_ns`` of state ``x``."""
        lim, st = self.limits, self.status
        flags = 0
        if guard_fired or not np.isfinite(x).all():
            flags |= NUMERIC
        else:
            flags |= self._bound(t_ns, x) | self._runaway(x)
            self._n_epoch += 1
            if self._n_epoch % lim.every == 0:
                self._plaus = self._plausibility(x)
            flags |= self._plaus
        if self._imu_nis > lim.imu_nis_max or self._imu_rej > lim.imu_reject_max:
            flags |= IMU_INNOVATION
        for m, r, _ in self._aid.values():
            if m > lim.imu_nis_max or r > lim.imu_reject_max:
                flags |= AIDING_INNOVATION
        if self.pitot.faulty():
            flags |= PITOT_SCALE
        st.flags = flags
        if flags & RESET_FLAGS == 0:
            st.unhealthy_since_ns = None
            st.reset_requested = False
            return st
        if st.unhealthy_since_ns is None:
            st.unhealthy_since_ns = t_ns
        long = t_ns - st.unhealthy_since_ns >= round(lim.reset_after_s * 1e9)
        st.reset_requested = bool(flags & IMMEDIATE) or long
        return st

    def _bound(self, t_ns: int, x: Arr) -> int:
        if self._fix is None:
            return 0
        t_f, lat, lon = self._fix
        p = x[self._pos]
        m, n = earth.radii(lat)
        h = float(p[2])
        d = math.hypot((float(p[0]) - lat) * (m + h), (float(p[1]) - lon) * (n + h) * math.cos(lat))
        lim = self.limits.bound_m + self.limits.bound_speed * max(0.0, (t_ns - t_f) * 1e-9)
        return POSITION_BOUND if d > lim else 0

    def _runaway(self, x: Arr) -> int:
        lim = self.limits
        v = x[self._vel] - x[self._wind]
        V2 = float(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        w = x[self._om]
        W2 = float(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        v_max = RUNAWAY_FACTOR * lim.airspeed_max
        w_max = RUNAWAY_FACTOR * lim.rate_max
        big = math.sqrt(V2) > v_max or math.sqrt(W2) > w_max
        return RUNAWAY if big else 0

    def _plausibility(self, x: Arr) -> int:
        lim = self.limits
        q = x[self._quat]
        r = quat_to_dcm(q)
        v_air = r.T @ (x[self._vel] - x[self._wind])
        V = float(np.linalg.norm(v_air))
        flags = 0
        if not lim.airspeed_min <= V <= lim.airspeed_max:
            flags |= AIRSPEED
        if V > 1.0:
            self.pitot.set_axial(float(v_air[0]) / V)
            alpha = math.atan2(float(v_air[2]), float(v_air[0]))
            beta = math.asin(max(-1.0, min(1.0, float(v_air[1]) / V)))
            if abs(alpha) > lim.alpha_max or abs(beta) > lim.beta_max:
                flags |= AIR_ANGLES
        if float(np.linalg.norm(x[self._om])) > lim.rate_max:
            flags |= BODY_RATE
        if self._coef is not None:
            z = np.abs(x[self._coef] - self._c0) / self._cs
            if float(z.max()) > lim.coef_sigmas:
                flags |= COEFFICIENTS
        return flags

    # ------------------------------------------------------------------ rollback
    def snapshot(self) -> tuple[object, ...]:
        """The monitor's state (saved with each saved state by the resource manager)."""
        st = self.status
        return (self._imu_nis, self._imu_rej, self._t_imu, self._fix, self._n_epoch,
                self._plaus, st.flags, st.unhealthy_since_ns, st.reset_requested,
                tuple(self._aid.items()), self.pitot.snapshot())  # fmt: skip

    def restore(self, snap: tuple[object, ...]) -> None:
        """Restore what :meth:`snapshot` returned."""
        (self._imu_nis, self._imu_rej, self._t_imu, self._fix, self._n_epoch, self._plaus,
         flags, since, reset, aid, pitot) = snap  # type: ignore[assignment]  # fmt: skip
        self.pitot.restore(pitot)  # type: ignore[arg-type]
        self._aid = dict(aid)  # type: ignore[call-overload]
        self.status = HealthStatus(flags, since, reset)  # type: ignore[arg-type]
