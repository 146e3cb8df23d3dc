"""Estimator tuning keys beyond :class:`~vdm_estimator.config.FilterConfig` (``docs/estimator.md``).

Optional keys of the platform YAML's ``filter:`` section, read by the one typed loader
(:func:`vdm_estimator.config.load_platform_config`, which rejects unknown keys and units) into
``PlatformConfig.tuning``, with the ``{value, unit, description}`` leaf convention and the
defaults below when a key is absent:

- ``filter.wind_model.vertical_sigma`` [m/s], ``filter.wind_model.vertical_tau_s`` [s]: the
  vertical wind is a first-order Gauss-Markov process about zero (stationary 1-sigma and time
  constant of the vertical turbulence); ``vertical_tau_s <= 0`` keeps the random walk of
  ``filter.process_noise.wind``.
- ``filter.wind_model.horizontal_sigma`` [m/s], ``horizontal_tau_s`` [s]: the horizontal wind
  is Gauss-Markov (gust sigma, gust time constant) about the mean-wind state ``wind_mean``
  (N, E), a random walk of ``mean_sigma`` [m/s/sqrt(s)] with its uncertainty in ``P``;
  ``horizontal_tau_s <= 0``: the wind is a random walk of ``filter.process_noise.wind``
  (``wind_mean`` then unused, decoupled).
- ``filter.wind_model.coast_sigma`` [m/s/sqrt(s)], ``coast_after_s`` [s]: horizontal wind drive
  used once no GNSS sample has been accepted for ``coast_after_s``, capped at the aided drive.
  The TP2 and ConcordeS defaults set it equal to the gust drive ``sqrt(2 sigma^2 / tau)``, i.e. the
  gusts stay free while coasting (round 3 in ``docs/estimator.md``: freezing them, 0.05, pushed
  the gust-induced side force into the yaw); a random-walk wind keeps its own noise.
- ``filter.coefficient_model.tau_s`` [s]: coefficient dynamics (:class:`CoefficientModel`).
- ``filter.coasting.consider_gyro_bias``, ``consider_accel_bias`` (true/false): while coasting
  the IMU bias blocks are consider states too (:class:`CoastingModel`).
- ``filter.health.*``: limits of the integrity monitor (``core/health.py`` HealthLimits).
- ``filter.recovery.*``: the sensor-rejection recovery policy (:class:`RecoveryPolicy`).
- ``filter.init.bias_w_sigma_max`` [rad/s]: cap on the 1-sigma of the gyro bias handed over by
  the conventional filter (its rows and columns of the initial covariance are scaled down, which
  keeps it positive definite); ``0`` or absent: no cap. Why: the VDM's side-force model lacks the
  control side force of a real airframe, so in long turns the lateral accelerometer keeps
  pulling the yaw one way and a loose gyro bias integrates that pull (rtf14: 0 -> 60 deg/h
  against a true 0.8 deg/h).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from vdm_estimator.config_reader import Reader
from vdm_estimator.core.health import HealthLimits


@dataclass(frozen=True)
class WindModel:
    """Vertical wind Gauss-Markov: stationary sigma [m/s], time constant [s] (<= 0: random walk)."""

    vertical_sigma: float = 1.0
    vertical_tau_s: float = 2.0
    horizontal_sigma: float = 1.5
    horizontal_tau_s: float = 8.0
    mean_sigma: float = 0.05  # random walk of the mean horizontal wind state [m/s/sqrt(s)]
    coast_sigma: float = 0.05  # horizontal wind random walk without GNSS aiding [m/s/sqrt(s)]
    coast_after_s: float = 1.0  # aiding lost this long -> coast_sigma [s]

    @property
    def horizontal_psd(self) -> float:
        """White-noise PSD of the horizontal Gauss-Markov drive [(m/s)^2/s]."""
        return 2.0 * self.horizontal_sigma**2 / self.horizontal_tau_s

    @property
    def vertical_psd(self) -> float:
        """White-noise PSD of the Gauss-Markov drive, ``2 sigma^2 / tau`` [(m/s)^2/s]."""
        return 2.0 * self.vertical_sigma**2 / self.vertical_tau_s


@dataclass(frozen=True)
class RecoveryPolicy:
    """After ``after_s`` [s] of consecutive gate rejections of a GNSS stream, its observed
    block (position for ``gnss_pos``, velocity for ``gnss_vel``) is decorrelated and inflated to
    the innovation and the sample fused with the gate off; ``after_s <= 0`` disables it."""

    after_s: float = 5.0


@dataclass(frozen=True)
class CoefficientModel:
    """Coefficient dynamics (``filter.coefficient_model``). ``tau_s > 0``: first-order
    Gauss-Markov toward the a-priori value with the a-priori sigma as stationary sigma, ``c_dot =
    -(c - c0) / tau + n``, ``E[n n] = 2 sigma0^2 / tau`` (a direction the flight does not excite
    returns to its prior, value and sigma); ``tau_s <= 0``: the random walk of
    ``process_noise.coef_rel``. Either way, while coasting the coefficients are held (no drift, no
    noise) and are consider states: updates use them with their covariance but do not change
    them (Schmidt-Kalman), so the IMU alone cannot steer them."""

    tau_s: float = 0.0


#: choices of ``filter.coasting.model_heading``
MODEL_HEADING = ("always", "aided", "never")


@dataclass(frozen=True)
class CoastingModel:
    """Which IMU bias blocks are consider states while coasting (``filter.coasting``).

    Without GNSS the only information on the IMU biases comes through the vehicle model, whose
    errors (coefficients, unmodelled side force, gusts) it would write into them: a gyro-bias z
    steered by the yaw-moment model turns straight into heading error. A considered bias keeps
    its estimate from the aided flight, its covariance keeps growing with its random walk and
    enters every update (Schmidt-Kalman), as an inertial coaster would carry it.

    ``model_heading`` (``filter.coasting.model_heading``): whether the model-based observations
    (IMU through the force and moment models, pitot, baro, RPM; not GNSS) may correct the
    heading "always", only while GNSS aids ("aided") or "never". Their only heading information
    is the sideslip the side-force and yaw-moment models infer, which an unmodelled lateral
    force or moment biases: measured on rtf15 and the JSBSim C172 the VDM's heading ran 9-25 deg
    off over an 8-minute outage while the gyro-only coaster's stayed within 0.3 deg."""

    consider_gyro_bias: bool = False
    consider_accel_bias: bool = False
    model_heading: str = "always"


@dataclass(frozen=True)
class InitCaps:
    """Caps on the initial covariance handed over by the conventional filter (0: none)."""

    bias_w_sigma_max: float = 0.0  # [rad/s]


@dataclass(frozen=True)
class Tuning:
    """All optional estimator tuning of one platform configuration."""

    wind: WindModel = WindModel()
    recovery: RecoveryPolicy = RecoveryPolicy()
    init: InitCaps = InitCaps()
    coef: CoefficientModel = CoefficientModel()
    health: HealthLimits = HealthLimits()
    coasting: CoastingModel = CoastingModel()


#: unit of each ``filter.health`` key (the :class:`HealthLimits` fields)
HEALTH_UNITS: dict[str, str] = {
    "airspeed_min": "m/s", "airspeed_max": "m/s", "alpha_max": "rad", "beta_max": "rad",
    "rate_max": "rad/s", "coef_sigmas": "-", "imu_nis_max": "-", "imu_reject_max": "-",
    "window_s": "s", "bound_m": "m", "bound_speed": "m/s", "reset_after_s": "s", "every": "-",
    "pitot_scale_max": "-",
}  # fmt: skip


def _opt(r: Reader, key: str, unit: str, default: float, nonneg: bool = True) -> float:
    if not r.has(key):
        return default
    v = r.number(key, unit)
    if nonneg and v < 0:
        raise r.err(key, f"must be >= 0, got {v}")
    return v


def parse_tuning(r: Reader) -> Tuning:
    """The optional tuning keys below ``filter`` (defaults where absent; a ``*_tau_s`` may be
    <= 0, every other value must be >= 0)."""
    d = WindModel()
    wm = "filter.wind_model"
    wind = WindModel(
        vertical_sigma=_opt(r, f"{wm}.vertical_sigma", "m/s", d.vertical_sigma),
        vertical_tau_s=_opt(r, f"{wm}.vertical_tau_s", "s", d.vertical_tau_s, False),
        horizontal_sigma=_opt(r, f"{wm}.horizontal_sigma", "m/s", d.horizontal_sigma),
        horizontal_tau_s=_opt(r, f"{wm}.horizontal_tau_s", "s", d.horizontal_tau_s, False),
        mean_sigma=_opt(r, f"{wm}.mean_sigma", "m/s/sqrt(s)", d.mean_sigma),
        coast_sigma=_opt(r, f"{wm}.coast_sigma", "m/s/sqrt(s)", d.coast_sigma),
        coast_after_s=_opt(r, f"{wm}.coast_after_s", "s", d.coast_after_s),
    )
    rec = RecoveryPolicy(_opt(r, "filter.recovery.after_s", "s", RecoveryPolicy().after_s, False))
    caps = InitCaps(_opt(r, "filter.init.bias_w_sigma_max", "rad/s", 0.0))
    coef = CoefficientModel(_opt(r, "filter.coefficient_model.tau_s", "s", 0.0, False))
    d_c = CoastingModel()
    mh = "filter.coasting.model_heading"

    def flag(k: str) -> bool:
        key = f"filter.coasting.{k}"
        return r.boolean(key) if r.has(key) else bool(getattr(d_c, k))

    coasting = CoastingModel(
        flag("consider_gyro_bias"),
        flag("consider_accel_bias"),
        r.string(mh, MODEL_HEADING) if r.has(mh) else d_c.model_heading,
    )
    return Tuning(wind, rec, caps, coef, _health(r), coasting)


def _health(r: Reader) -> HealthLimits:
    """``filter.health`` leaves over the :class:`HealthLimits` defaults (``every`` an integer)."""
    d = HealthLimits()
    vals: dict[str, float | int] = {}
    for f in fields(HealthLimits):
        unit = HEALTH_UNITS.get(f.name)
        if unit is None:  # a new limit without a unit here: read it only as dimensionless
            unit = "-"
        v = _opt(r, f"filter.health.{f.name}", unit, float(getattr(d, f.name)))
        vals[f.name] = max(1, int(v)) if f.name == "every" else v
    return HealthLimits(**vals)  # type: ignore[arg-type]
