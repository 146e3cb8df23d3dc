"""GiiNav: conventional INS/GNSS navigator with in-air alignment (library entry point).

Units/frames (``docs/conventions.md``): time ``t_ns`` int GPS ns; ``lla`` [rad, rad, m]
(ellipsoidal height); ``v_n`` [m/s] NED; ``q_nb`` scalar-first Hamilton, body FRD -> NED;
``f_b`` [m/s^2], ``omega_b`` [rad/s] IMU interval averages stamped at the interval end;
``bias_f`` [m/s^2], ``bias_w`` [rad/s]; covariance of the error state
``[dp_NED (m), dv_n, dtheta_b (rad), db_a, db_g, (dw_n)]``.

Robustness: an IMU gap of ``realign_gap_s`` or more, or a state the numerical guard finds
non-finite or absurd (speed, height, covariance), drops the EKF and re-aligns in the air
(logged, counted in :attr:`GiiNav.resets` by reason); a GNSS fix whose stamp was already seen on
its stream is dropped (:attr:`GiiNav.duplicates`).
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared import earth
from shared.rotations import quat_to_dcm
from vdm_estimator.giinav import _kernels as kern
from vdm_estimator.giinav import _meas_kernels as mkern
from vdm_estimator.giinav.align import InAirAligner
from vdm_estimator.giinav.config import GiiNavConfig
from vdm_estimator.giinav.ekf import FusionStats, InsEkf

Arr = npt.NDArray[np.float64]
log = logging.getLogger(__name__)

#: reasons of a re-alignment (keys of :attr:`GiiNav.resets`)
IMU_GAP, GUARD = "imu_gap", "guard"


@dataclass(frozen=True)
class GiiNavSolution:
    """Navigation solution at ``t_ns``; ``covariance`` (n, n) of the error state (n = 15/18)."""

    t_ns: int
    lla: Arr
    v_n: Arr
    q_nb: Arr
    bias_f: Arr
    bias_w: Arr
    covariance: Arr
    aligned: bool
    wind_n: Arr | None = None


@dataclass(frozen=True)
class VdmInitialState:
    """What the VDM filter needs to start, at ``t_ns`` (GPS ns).

    ``lla`` CoM [rad, rad, m], ``v_n`` [m/s], ``q_nb``, ``bias_f`` [m/s^2], ``bias_w`` [rad/s];
    ``covariance`` (15, 15) of ``[dp_NED (m), dv_n, dtheta_b (body right-perturbation, rad),
    db_f, db_w]`` (``docs/conventions.md``); ``wind_n``/``wind_cov`` (3,)/(3, 3) when the
    navigator estimates wind (dead-reckoning variant), else None; ``omega_b`` (3,) [rad/s] the
    last bias-corrected gyro sample (for the VDM angular-velocity state).
    """

    t_ns: int
    lla: Arr
    v_n: Arr
    q_nb: Arr
    bias_f: Arr
    bias_w: Arr
    covariance: Arr
    wind_n: Arr | None = None
    wind_cov: Arr | None = None
    omega_b: Arr | None = None


def _check_vec(name: str, v: Arr, size: int) -> Arr:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.size != size or not math.isfinite(float(a.sum())):
        raise ValueError(f"GiiNav.{name}: expected {size} finite values, got {v!r}")
    return a


class GiiNav:
    """INS/GNSS navigator: aligns in the air, then runs the error-state EKF."""

    def __init__(self, config: GiiNavConfig | None = None) -> None:
        self.cfg = config or GiiNavConfig()
        self.ekf = InsEkf(self.cfg)
        self.aligner = InAirAligner()
        self.gnss_enabled = True
        self.suppressed = 0
        self._lever = np.asarray(self.cfg.lever_gnss, float)
        self._last_pos: tuple[int, Arr, Arr] | None = None
        self._last_vel: tuple[int, Arr] | None = None
        self._t_ns = 0
        self._airborne_since: int | None = None
        self.resets: dict[str, int] = {IMU_GAP: 0, GUARD: 0}
        self.duplicates = 0
        self._seen: dict[str, deque[int]] = {}

    @property
    def aligned(self) -> bool:
        """True once the EKF runs (alignment handed over or explicit initialisation)."""
        return self.ekf.initialised

    @property
    def stats(self) -> dict[str, FusionStats]:
        """Accepted/rejected counters per measurement kind."""
        return self.ekf.stats

    def initialise(
        self,
        t_ns: int,
        lla: Arr,
        v_n: Arr,
        q_nb: Arr,
        P0: Arr | None = None,
        w_n: Arr | None = None,
    ) -> None:
        """Skip alignment: start the EKF from a known state (``P0`` default from config)."""
        P = self._default_p0(np.asarray(q_nb, float), self.cfg.init_yaw_sigma, 2.0, 0.3)
        self.ekf.initialise(t_ns, lla, v_n, q_nb, P if P0 is None else P0, w_n=w_n)
        self._t_ns = int(t_ns)

    def _default_p0(self, q_nb: Arr, yaw_sigma: float, pos_sigma: float, vel_sigma: float) -> Arr:
        n, imu = self.ekf.n, self.cfg.imu
        P = np.zeros((n, n))
        P[0:3, 0:3] = np.eye(3) * pos_sigma**2
        P[3:6, 3:6] = np.eye(3) * vel_sigma**2
        R = quat_to_dcm(q_nb)
        att_n = np.diag([self.cfg.init_att_sigma**2] * 2 + [yaw_sigma**2])
        P[6:9, 6:9] = R.T @ att_n @ R
        P[9:12, 9:12] = np.eye(3) * imu.accel_bias_init_sigma**2
        P[12:15, 12:15] = np.eye(3) * imu.gyro_bias_init_sigma**2
        if n == 18:
            P[15:18, 15:18] = np.diag([self.cfg.wind_init_sigma**2] * 2 + [0.5**2])
        return P

    def set_gnss_enabled(self, enabled: bool) -> None:
        """Suppress (False) or allow (True) GNSS fusion (outage simulation / coasting)."""
        self.gnss_enabled = bool(enabled)

    # -- sensors ------------------------------------------------------------------------------
    def process_imu(self, t_ns: int, f_b: Arr, omega_b: Arr) -> None:
        """IMU sample: ``f_b`` (3,) [m/s^2], ``omega_b`` (3,) [rad/s], interval averages.

        After a gap of ``realign_gap_s`` or more the navigator re-aligns in the air from this
        sample on; a sample that makes the state non-finite re-aligns and raises ValueError."""
        t_ns = int(t_ns)
        if t_ns <= self._t_ns:
            raise ValueError(f"GiiNav.process_imu: t_ns {t_ns} not after {self._t_ns}")
        row = np.empty(7)
        try:
            row[1:4] = f_b
            row[4:7] = omega_b
        except ValueError as exc:
            raise ValueError(f"GiiNav.process_imu: f_b/omega_b must be 3-vectors ({exc})") from exc
        if not math.isfinite(row[1:7].sum()):
            raise ValueError(f"GiiNav.process_imu: non-finite sample at t_ns={t_ns}")
        gap_s = (t_ns - self._t_ns) * 1e-9
        if self._t_ns and gap_s >= self.cfg.realign_gap_s:
            self.realign(t_ns, IMU_GAP, f"IMU gap of {gap_s:.2f} s")
        self._t_ns = t_ns
        if self.ekf.initialised:
            try:
                self.ekf.predict_row(t_ns, row)
            except ValueError as exc:
                self.realign(t_ns, GUARD, str(exc))
                raise
            # the airborne rule on every sample: at telemetry rates (10-Hz IMU, 5-Hz GNSS) the
            # GNSS updates fold the covariance before fold_every IMU samples accumulate, so a
            # check tied to the fold never ran and the VDM never started
            self._update_airborne(t_ns)
            if self.ekf._since_fold == 0:
                self.guard(t_ns)
        else:
            self.aligner.process_imu(t_ns, row[1:4], row[4:7])
            q = self.aligner.ahrs.q
            if q is not None and not math.isfinite(float(q.sum())):
                self.realign(t_ns, GUARD, "non-finite alignment attitude")

    def guard(self, t_ns: int) -> bool:
        """Numerical guard: re-align (and return False) if the EKF state or covariance is
        non-finite, or the speed or height beyond the configured limits."""
        if not self.ekf.initialised:
            return True
        x, P = self.ekf.x, self.ekf.P
        why = None
        if not (math.isfinite(float(x.sum())) and math.isfinite(float(P.sum()))):
            why = "non-finite state"
        else:
            speed = float(np.linalg.norm(x[kern.VEL : kern.VEL + 3]))
            h = float(x[kern.POS + 2])
            lo, hi = self.cfg.guard_height_m
            if speed > self.cfg.guard_max_speed or not lo <= h <= hi:
                why = f"absurd state (speed {speed:.3g} m/s, height {h:.3g} m)"
        if why is None:
            return True
        self.realign(t_ns, GUARD, why)
        return False

    def realign(self, t_ns: int, reason: str, detail: str) -> None:
        """Drop the EKF and the alignment and align again in the air from the next samples
        (the fusion counters are kept); counted in :attr:`resets` under ``reason``."""
        self.resets[reason] = self.resets.get(reason, 0) + 1
        log.warning("GiiNav: %s at t_ns=%d: re-aligning in the air", detail, t_ns)
        stats = self.ekf.stats
        self.ekf = InsEkf(self.cfg)
        self.ekf.stats = stats
        self.aligner = InAirAligner()
        self._airborne_since = None

    def _duplicate(self, stream: str, t_ns: int) -> bool:
        """Whether ``t_ns`` was already seen on ``stream`` (then counted in ``duplicates``)."""
        seen = self._seen.get(stream)
        if seen is None:
            seen = self._seen[stream] = deque(maxlen=self.cfg.dedup_window)
        if t_ns in seen:
            self.duplicates += 1
            return True
        seen.append(t_ns)
        return False

    def process_imu_batch(self, t_ns: npt.NDArray[np.int64], f_b: Arr, omega_b: Arr) -> None:
        """Many IMU samples at once (offline replay): ``t_ns`` (k,), ``f_b``/``omega_b`` (k, 3).

        Same result as k calls of :meth:`process_imu`, with one kernel call per fold chunk.
        """
        t = np.asarray(t_ns, dtype=np.int64)
        if t.size == 0:
            return
        if not self.ekf.initialised:
            for i in range(t.size):
                self.process_imu(int(t[i]), f_b[i], omega_b[i])
                if self.ekf.initialised:
                    self.process_imu_batch(t[i + 1 :], f_b[i + 1 :], omega_b[i + 1 :])
                    return
            return
        steps = np.diff(t, prepend=np.int64(self._t_ns))
        if steps.max() * 1e-9 >= self.cfg.realign_gap_s:  # a gap: sample-wise, re-aligning
            for i in range(t.size):
                self.process_imu(int(t[i]), f_b[i], omega_b[i])
            return
        rows = np.empty((t.size, 7))
        rows[:, 1:4] = f_b
        rows[:, 4:7] = omega_b
        self.ekf.predict_batch(t, rows)
        self._t_ns = int(t[-1])
        self._update_airborne(self._t_ns)
        self.guard(self._t_ns)

    def process_gnss_pos(self, t_ns: int, lla: Arr, sigma_ned: Arr) -> bool:
        """GNSS antenna position [rad, rad, m], 1-sigma NED (3,) [m], stamped at its own time.

        Returns True if fused (or queued for delayed fusion, see :meth:`InsEkf.fuse`)."""
        lla_a = _check_vec("process_gnss_pos lla", lla, 3)
        sig = _check_vec("process_gnss_pos sigma_ned", sigma_ned, 3)
        if not float(sig.min()) > 0.0:
            raise ValueError(f"GiiNav.process_gnss_pos: sigma_ned must be > 0, got {sig}")
        if self._duplicate("gnss_pos", int(t_ns)):
            return False
        self._last_pos = (int(t_ns), lla_a, sig)
        if not self.ekf.initialised:
            return False
        if not self.gnss_enabled:
            self.suppressed += 1
            return False
        lever = self._lever
        ok = self.ekf.fuse(
            "gnss_pos", int(t_ns), lambda x, n, dto: mkern.gnss_pos_k(x, n, lla_a, sig, lever, dto)
        )
        return self.guard(self._t_ns) and ok

    def process_gnss_vel(self, t_ns: int, v_n: Arr, sigma: Arr | float) -> bool:
        """GNSS antenna velocity NED [m/s], 1-sigma scalar or (3,) [m/s]. True if fused/queued."""
        v = _check_vec("process_gnss_vel v_n", v_n, 3)
        sig = np.empty(3)
        sig[:] = sigma
        if not float(sig.min()) > 0.0:
            raise ValueError(f"GiiNav.process_gnss_vel: sigma must be > 0, got {sig}")
        if self._duplicate("gnss_vel", int(t_ns)):
            return False
        self._last_vel = (int(t_ns), v)
        if not self.ekf.initialised:
            if not self.gnss_enabled:
                self.suppressed += 1
                return False
            self.aligner.process_gnss_vel(int(t_ns), v, float(sig.max()))
            if self.aligner.aligned and self._last_pos is not None:
                self._hand_over()
            return False
        if not self.gnss_enabled:
            self.suppressed += 1
            return False
        lever = self._lever
        ok = self.ekf.fuse(
            "gnss_vel", int(t_ns), lambda x, n, dto: mkern.gnss_vel_k(x, n, v, sig, lever)
        )
        return self.guard(self._t_ns) and ok

    def process_airspeed(self, t_ns: int, tas: float) -> bool:
        """Pitot true airspeed along body x [m/s] + synthetic zero sideslip (wind states only).

        Before alignment the airspeed feeds the tilt AHRS's centripetal correction. Samples
        below 5 m/s are ignored (no fusion, not counted).
        """
        if not math.isfinite(tas):
            raise ValueError(f"GiiNav.process_airspeed: tas must be finite, got {tas!r}")
        if not self.ekf.initialised:
            self.aligner.ahrs.set_airspeed(int(t_ns), float(tas))
            return False
        if not self.cfg.wind_states or tas < 5.0:
            return False
        cfg = self.cfg
        return self.ekf.fuse(
            "airspeed",
            int(t_ns),
            lambda x, n, dto: mkern.airspeed_k(
                x, n, float(tas), cfg.airspeed_sigma, cfg.sideslip_sigma
            ),
        )

    def _hand_over(self) -> None:
        assert self._last_pos is not None and self._last_vel is not None
        t_p, lla_p, sig_p = self._last_pos
        t_v, v = self._last_vel
        q = self.aligner.q_nb()
        _, yaw_sd = self.aligner.yaw()
        R = quat_to_dcm(q)
        lat, h = float(lla_p[0]), float(lla_p[2])
        off_n = -(R @ self._lever) + v * (self._t_ns - t_p) * 1e-9
        lla = lla_p + earth.d_inv(lat, h) * off_n
        P0 = self._default_p0(q, max(yaw_sd, math.radians(1.0)), float(sig_p.max()) + 0.5, 0.5)
        self.ekf.initialise(self._t_ns, lla, v, q, P0)

    # -- outputs ------------------------------------------------------------------------------
    def solution(self) -> GiiNavSolution:
        """Current solution (before alignment: AHRS attitude, last GNSS fix, ``aligned=False``)."""
        if self.ekf.initialised:
            self.ekf.flush()
            x = self.ekf.x
            return GiiNavSolution(
                self.ekf.t_ns,
                x[kern.POS : kern.POS + 3].copy(),
                x[kern.VEL : kern.VEL + 3].copy(),
                x[kern.QUAT : kern.QUAT + 4].copy(),
                x[kern.BA : kern.BA + 3].copy(),
                x[kern.BG : kern.BG + 3].copy(),
                self.ekf.covariance(),
                True,
                x[kern.WIND : kern.WIND + 3].copy() if self.cfg.wind_states else None,
            )
        lla = self._last_pos[1] if self._last_pos else np.full(3, np.nan)
        v = self._last_vel[1] if self._last_vel else np.full(3, np.nan)
        q = self.aligner.q_nb() if self.aligner.ahrs.q is not None else np.array([1.0, 0, 0, 0])
        n = self.ekf.n
        return GiiNavSolution(
            self._t_ns,
            lla.copy(),
            v.copy(),
            q,
            np.zeros(3),
            np.zeros(3),
            np.diag(np.full(n, np.inf)),
            False,
        )

    def _update_airborne(self, t_ns: int) -> None:
        ok = float(np.linalg.norm(self.ekf.x[kern.VEL : kern.VEL + 3])) > self.cfg.airborne_speed
        if not ok:
            self._airborne_since = None
        elif self._airborne_since is None:
            self._airborne_since = t_ns

    def ready_for_vdm(self) -> bool:
        """Event rule: aligned and speed > ``airborne_speed`` for ``airborne_hold_s`` seconds."""
        return self._airborne_since is not None and (
            self._t_ns - self._airborne_since >= int(self.cfg.airborne_hold_s * 1e9)
        )

    def initial_state_for_vdm(self) -> VdmInitialState:
        """Position, velocity, attitude, biases and their 15x15 covariance (+ wind if estimated)."""
        if not self.ekf.initialised:
            raise RuntimeError("GiiNav.initial_state_for_vdm: not aligned yet")
        s = self.solution()
        P = s.covariance
        return VdmInitialState(
            s.t_ns,
            s.lla,
            s.v_n,
            s.q_nb,
            s.bias_f,
            s.bias_w,
            P[0:15, 0:15].copy(),
            s.wind_n,
            P[15:18, 15:18].copy() if P.shape[0] == 18 else None,
            self.ekf.x[kern.WLAST : kern.WLAST + 3] - s.bias_w,
        )
