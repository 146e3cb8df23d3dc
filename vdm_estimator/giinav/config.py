"""Configuration dataclasses of GiiNav: IMU noise model and filter settings (SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

_DEG = math.pi / 180.0
_SQRT_H = 60.0  # sqrt(3600 s)


@dataclass(frozen=True)
class ImuNoise:
    """IMU stochastic model.

    ``vrw`` velocity random walk [m/s/sqrt(s)], ``arw`` angle random walk [rad/sqrt(s)].
    Bias instability as first-order Gauss-Markov (``*_tau`` > 0, steady-state ``*_sigma``) or
    random walk (``*_tau`` <= 0, density ``*_rw`` [unit/sqrt(s)]). ``*_init_sigma`` is the turn-on
    bias uncertainty used for the initial covariance [m/s^2, rad/s].
    """

    vrw: float
    arw: float
    accel_bias_sigma: float
    accel_bias_tau: float
    gyro_bias_sigma: float
    gyro_bias_tau: float
    accel_bias_init_sigma: float
    gyro_bias_init_sigma: float
    accel_bias_rw: float = 0.0
    gyro_bias_rw: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "vrw",
            "arw",
            "accel_bias_sigma",
            "gyro_bias_sigma",
            "accel_bias_init_sigma",
            "gyro_bias_init_sigma",
        ):
            val = getattr(self, name)
            if not (math.isfinite(val) and val >= 0.0):
                raise ValueError(f"ImuNoise.{name} must be finite and >= 0, got {val!r}")

    def bias_psd(self) -> tuple[float, float]:
        """Continuous driving-noise PSD of accel and gyro bias [(unit)^2/s]."""
        qa = (
            2.0 * self.accel_bias_sigma**2 / self.accel_bias_tau
            if self.accel_bias_tau > 0
            else self.accel_bias_rw**2
        )
        qg = (
            2.0 * self.gyro_bias_sigma**2 / self.gyro_bias_tau
            if self.gyro_bias_tau > 0
            else self.gyro_bias_rw**2
        )
        return qa, qg

    @classmethod
    def stim318(cls) -> ImuNoise:
        """STIM318-class tactical IMU (PARAMETERS.md: ARW 0.15 deg/rt(h), 0.3 deg/h, 0.05 mg)."""
        return cls(
            vrw=0.04 / _SQRT_H,
            arw=0.15 * _DEG / _SQRT_H,
            accel_bias_sigma=0.05e-3 * 9.80665,
            accel_bias_tau=1000.0,
            gyro_bias_sigma=0.3 * _DEG / 3600.0,
            gyro_bias_tau=1000.0,
            accel_bias_init_sigma=0.5e-3 * 9.80665,
            gyro_bias_init_sigma=2.0 * _DEG / 3600.0,
        )

    @classmethod
    def low_cost_mems(cls) -> ImuNoise:
        """Low-cost MEMS (Laupre et al. 2019: 0.005 deg/s/rt(Hz), 67 ug/rt(Hz), GM 200 s)."""
        return cls(
            vrw=67e-6 * 9.80665,
            arw=0.005 * _DEG,
            accel_bias_sigma=0.15e-3 * 9.80665,
            accel_bias_tau=200.0,
            gyro_bias_sigma=31.0 * _DEG / 3600.0,
            gyro_bias_tau=200.0,
            accel_bias_init_sigma=8e-3 * 9.80665,
            gyro_bias_init_sigma=720.0 * _DEG / 3600.0,
        )


@dataclass(frozen=True)
class GiiNavConfig:
    """GiiNav filter settings.

    ``lever_gnss`` r_bG [m, body]; ``gate_prob`` chi-square gate probability; ``max_delay_s``
    how far back a delayed measurement may be fused; ``fold_every`` IMU samples between
    covariance propagations; ``wind_states`` adds wind NED (3) to the error state (dead-reckoning
    baseline); ``wind_rw`` [m/s/sqrt(s)] horizontal and ``wind_rw_down`` vertical wind random walk;
    ``airspeed_sigma`` [m/s] TAS noise; ``sideslip_sigma`` [m/s] synthetic zero lateral air
    velocity; ``airborne_speed`` [m/s] and ``airborne_hold_s`` [s] the VDM hand-over rule;
    ``realign_gap_s`` [s] the IMU gap after which the navigator re-aligns in the air (the EKF
    propagates steps < 1 s only); ``guard_max_speed`` [m/s] and ``guard_height_m`` [m] the
    numerical guard (a non-finite or absurd state re-aligns too); ``dedup_window`` how many
    recent GNSS stamps per stream are kept to drop duplicated fixes.
    """

    imu: ImuNoise = field(default_factory=ImuNoise.stim318)
    lever_gnss: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gate_prob: float = 0.99999
    max_delay_s: float = 0.5
    recovery_s: float = 5.0  # reject GNSS this long, then reset its block (ekf.InsEkf._update)
    fold_every: int = 10
    wind_states: bool = False
    wind_init_sigma: float = 5.0
    wind_rw: float = 0.05
    wind_rw_down: float = 0.005
    airspeed_sigma: float = 0.5
    sideslip_sigma: float = 1.0
    init_att_sigma: float = 2.0 * _DEG
    init_yaw_sigma: float = 10.0 * _DEG
    airborne_speed: float = 12.0
    airborne_hold_s: float = 5.0
    realign_gap_s: float = 1.0  # an IMU gap this long [s]: re-align in the air
    guard_max_speed: float = 300.0  # numerical guard: |v_n| beyond this [m/s] is absurd
    guard_height_m: tuple[float, float] = (-2000.0, 50_000.0)  # and a height outside this
    dedup_window: int = 32  # GNSS stamps remembered per stream to drop duplicated fixes

    def __post_init__(self) -> None:
        if not 0.5 < self.gate_prob < 1.0:
            raise ValueError(f"GiiNavConfig.gate_prob must be in (0.5, 1), got {self.gate_prob}")
        if self.fold_every < 1:
            raise ValueError(f"GiiNavConfig.fold_every must be >= 1, got {self.fold_every}")
        if len(self.lever_gnss) != 3:
            raise ValueError("GiiNavConfig.lever_gnss must have 3 elements [m, body]")
        if self.max_delay_s < 0.0:
            raise ValueError(f"GiiNavConfig.max_delay_s must be >= 0, got {self.max_delay_s}")
        if not 0.0 < self.realign_gap_s <= 1.0:
            raise ValueError(
                f"GiiNavConfig.realign_gap_s must be in (0, 1], got {self.realign_gap_s}"
            )
