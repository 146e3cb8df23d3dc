"""Platform configuration: YAML validated into typed, frozen objects at start-up.

Every leaf entry of a platform YAML is a mapping ``{value, unit, description, source}`` with
optional ``min``/``max`` bounds (coefficients also carry ``sigma`` and ``sign``).
:func:`load_platform_config` is the one loader of the whole file: it checks presence, type,
unit and bounds of every key, rejects keys it does not know (:mod:`vdm_estimator.config_reader`)
and raises :class:`ConfigError` naming the file and the dotted key path on the first problem.
Units are SI (see ``docs/conventions.md``). The optional estimator tuning below ``filter`` is
read into ``PlatformConfig.tuning`` (:mod:`vdm_estimator.tuning`).

``platform.kind`` chooses the generated VDM model (:data:`KIND_MODELS`); ``platform.name`` is
free. Whether the file's actuators and coefficients match that model is checked by
:func:`vdm_estimator.config_model.check_model` (``vdmnav config-check``, ``navigate``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from shared.atmosphere import isa_density
from vdm_estimator.config_reader import ConfigError, Reader
from vdm_estimator.tuning import Tuning, parse_tuning

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
SCHEMA = 1
#: airframe kinds and the generated VDM model each one uses (``vdm_estimator/generated``):
#: any ``platform.name`` works, the code belongs to the kind (``docs/new-platform.md``)
KIND_MODELS: dict[str, str] = {"conventional": "tp2", "delta": "concordes"}
PLATFORM_KINDS = tuple(KIND_MODELS)
#: ``atmosphere.model`` choices (``PlatformConfig.density``)
ATMOSPHERES = ("isa", "constant")
#: the model names accepted as ``platform.kind`` spellings, and the kinds of the shipped configs
KIND_ALIASES: dict[str, str] = {m: k for k, m in KIND_MODELS.items()}
#: unit of an actuator's state by actuator name (others: surface deflections, rad)
ACTUATOR_UNITS: dict[str, str] = {"n": "rev/s"}
#: units a non-dimensional coefficient may be written in, and its extra leaf fields
COEFFICIENT_UNITS = ("-", "1/rad", "1/rad^2")
COEFFICIENT_META = frozenset({"sigma", "sign"})


@dataclass(frozen=True)
class CommandMap:
    """A measured command -> steady actuator state table (a bench test): piecewise linear between
    the points, held at the end values outside them (a servo's throw, a motor's full power).
    ``command`` strictly increasing, normalised as the commands are (docs/conventions.md)."""

    command: tuple[float, ...]
    value: tuple[float, ...]

    def __call__(self, u: npt.ArrayLike) -> npt.NDArray[np.float64]:
        return np.interp(np.asarray(u, dtype=np.float64), self.command, self.value)


@dataclass(frozen=True)
class ActuatorConfig:
    """One actuator of eq. (5): ``a_dot = (g(u) - a) / tau`` with the steady state ``g(u)`` of
    command ``u`` the paper's linear map ``gain * u + offset``, or a measured table ``map``
    (:class:`CommandMap`; ``gain`` 1 and ``offset`` 0 then, and the generated code is fed
    ``g(u)`` in place of ``u``: :meth:`VdmPlatform.model_commands`)."""

    name: str  #: state name in the generated layout (``n``, ``da``, ...)
    command: str  #: the autopilot command channel that drives it (``throttle``, ...)
    tau: float  #: time constant [s]
    gain: float  #: state per unit command
    offset: float  #: state at zero command
    sigma: float  #: process noise density of the actuator state
    map: CommandMap | None = None  #: measured steady state per command, replacing gain/offset

    def target(self, u: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Steady actuator state ``g(u)`` for command(s) ``u``."""
        if self.map is not None:
            return self.map(u)
        return self.gain * np.asarray(u, dtype=np.float64) + self.offset

    @property
    def scale(self) -> float:
        """A typical magnitude of the state [its unit]: ``|gain| + |offset|``, or the table's
        largest value."""
        if self.map is not None:
            return float(np.max(np.abs(self.map.value)))
        return abs(self.gain) + abs(self.offset)


@dataclass(frozen=True)
class CoefficientPrior:
    """A-priori value and 1-sigma of one aerodynamic coefficient (eq. (16))."""

    name: str
    value: float
    sigma: float
    #: physical sign the estimate must keep: -1 (<= 0), +1 (>= 0) or 0 (free); e.g. the damping
    #: derivatives are negative for every airframe that flies (docs/estimator.md, round 3)
    sign: int = 0


@dataclass(frozen=True)
class SensorConfig:
    """Observation settings of one sensor; ``noise`` maps a key (``sigma_f``...) to its values."""

    name: str
    enabled: bool
    period_s: float
    wait_s: float
    gate: float
    noise: Mapping[str, tuple[float, ...]]
    #: optional measuring range (``accel_full_scale`` [m/s^2], ``gyro_full_scale`` [rad/s])
    limits: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ProcessNoise:
    """Process-noise densities of the VDM filter (see ``docs/estimator.md``)."""

    force: float
    moment: float
    wind: float
    coef_rel: float
    bias_f: float
    bias_w: float


@dataclass(frozen=True)
class FilterConfig:
    """EKF timing, buffering, process noise and initialisation settings."""

    period_s: float
    reduce_after_s: float
    retention_s: float
    buffer_capacity: int
    process_noise: ProcessNoise
    init_wind_sigma: float
    init_omega_sigma: float


@dataclass(frozen=True)
class PlatformConfig:
    """A whole platform configuration (airframe, actuators, coefficients, sensors, filter)."""

    path: str
    name: str
    kind: str
    mass: float
    inertia: tuple[tuple[float, float, float], ...]  #: tensor I^b of eq. (4) [kg m^2]
    S: float
    b: float
    c: float
    D: float
    rho: float
    actuators: tuple[ActuatorConfig, ...]
    coefficients: tuple[CoefficientPrior, ...]
    r_bI: tuple[float, float, float]
    r_bG: tuple[float, float, float]
    r_bP: tuple[float, float, float]
    sensors: Mapping[str, SensorConfig]
    filter: FilterConfig
    #: optional estimator tuning (``filter.wind_model``, ``recovery``, ``health``, ...)
    tuning: Tuning = field(default_factory=Tuning)
    #: ``config`` (the file's ``coefficients`` section) or ``generic`` (the kind's priors,
    #: :func:`generic_coefficients`, for a config written without the section)
    coefficients_source: str = "config"
    extra: Mapping[str, Any] = field(default_factory=dict)
    #: ``atmosphere.model``: ``constant`` (``rho`` whatever the height; the default) or ``isa``
    #: (the ISA troposphere's density at the height state, ``shared.atmosphere``; measured no
    #: better on the evaluation flights, which stay near 500 m: ``docs/estimator.md`` round 7)
    atmosphere: str = "constant"

    def density(self, h_m: float | None) -> float:
        """Air density [kg/m^3] the VDM uses at height ``h_m`` [m] (None or non-finite with the
        ISA model: ``rho``, the configured value)."""
        if self.atmosphere == "constant" or h_m is None or not math.isfinite(h_m):
            return self.rho
        return isa_density(h_m)

    @property
    def model(self) -> str:
        """Name of the generated VDM model of this platform's kind (``tp2``, ``concordes``)."""
        return KIND_MODELS[self.kind]

    @property
    def coefficient_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.coefficients)

    @property
    def command_names(self) -> tuple[str, ...]:
        return tuple(a.command for a in self.actuators)

    def coefficient_values(self) -> npt.NDArray[np.float64]:
        return np.array([c.value for c in self.coefficients])

    def coefficient_sigmas(self) -> npt.NDArray[np.float64]:
        return np.array([c.sigma for c in self.coefficients])

    def named_parameters(self) -> dict[str, float]:
        """Every scalar constant by the names the generated code uses (``P_NAMES``)."""
        # products of inertia are the negated off-diagonal tensor elements (conventions.md)
        (ixx, nixy, nixz), (_, iyy, niyz), (_, _, izz) = self.inertia
        ixy, ixz, iyz = -nixy, -nixz, -niyz
        out: dict[str, float] = {
            "m": self.mass, "Ixx": ixx, "Iyy": iyy, "Izz": izz, "Ixy": ixy, "Ixz": ixz,
            "Iyz": iyz, "S": self.S, "b": self.b, "c": self.c, "D": self.D, "rho": self.rho,
        }  # fmt: skip
        for a in self.actuators:
            out[f"tau_{a.name}"] = a.tau
            out[f"gain_{a.name}"] = a.gain
            out[f"offset_{a.name}"] = a.offset
        for prefix, vec in (("r_bI", self.r_bI), ("r_bG", self.r_bG), ("r_bP", self.r_bP)):
            for axis, v in zip("xyz", vec, strict=True):
                out[f"{prefix}_{axis}"] = v
        for c in self.coefficients:
            out[c.name] = c.value
        return out

    def param_vector(
        self, names: tuple[str, ...] | list[str], overrides: Mapping[str, float] | None = None
    ) -> npt.NDArray[np.float64]:
        """The parameter vector ``p`` in the order ``names`` (e.g. a generated ``P_NAMES``);
        ``overrides`` replaces values by name (e.g. coefficients frozen at their estimates)."""
        table = self.named_parameters()
        if overrides:
            table.update(overrides)
        missing = [n for n in names if n not in table]
        if missing:
            raise ConfigError(f"{self.path}: no value for parameter(s) {missing}")
        return np.array([table[n] for n in names], dtype=np.float64)

    def with_coefficients(
        self, values: Mapping[str, float], sigmas: Mapping[str, float] | None = None
    ) -> PlatformConfig:
        """A copy with other a-priori coefficient values (and sigmas)."""
        unknown = set(values) - set(self.coefficient_names)
        if unknown:
            raise ConfigError(f"{self.path}: unknown coefficient(s) {sorted(unknown)}")
        new = tuple(
            CoefficientPrior(
                c.name,
                float(values.get(c.name, c.value)),
                float((sigmas or {}).get(c.name, c.sigma)),
                c.sign,
            )
            for c in self.coefficients
        )
        return dataclasses.replace(self, coefficients=new)


def _vec3(r: Reader, key: str) -> tuple[float, float, float]:
    v = r.numbers(key, "m", 3)
    return (v[0], v[1], v[2])


def _actuators(r: Reader) -> tuple[ActuatorConfig, ...]:
    items = r.node("actuators")
    if not isinstance(items, list) or not items:
        raise r.err("actuators", "expected a non-empty list")
    out = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise r.err(f"actuators[{i}]", "expected a mapping")
        sub = r.sub(f"actuators[{i}]", item)
        name = sub.string("name")
        unit = ACTUATOR_UNITS.get(name, "rad")  # a surface deflection unless a propeller
        cmap = _command_map(sub, unit) if sub.has("map") else None
        if cmap is not None and (sub.has("gain") or sub.has("offset")):
            raise sub.err("map", "give either 'map' or 'gain' and 'offset', not both")
        out.append(
            ActuatorConfig(
                name=name,
                command=sub.string("command"),
                tau=sub.number("tau", "s"),
                gain=1.0 if cmap is not None else sub.number("gain", unit),
                offset=0.0 if cmap is not None else sub.number("offset", unit),
                sigma=sub.number("sigma", f"{unit}/sqrt(s)"),
                map=cmap,
            )
        )
    return tuple(out)


def _command_map(r: Reader, unit: str) -> CommandMap:
    """``map: {command: [u...], value: [a...], unit, description, source}``: at least two
    points, commands strictly increasing, values finite (within min/max when given)."""
    r.extra_meta[r.full("map")] = frozenset({"command"})
    value = r.numbers("map", unit, size=None)
    raw = r.node("map").get("command")
    if not isinstance(raw, list) or len(raw) != len(value) or len(value) < 2:
        raise r.err("map", f"expected 'command' and 'value' lists of the same length >= 2, "
                    f"got {raw!r} and {list(value)!r}")  # fmt: skip
    cmd = []
    for j, c in enumerate(raw):
        if isinstance(c, bool) or not isinstance(c, int | float) or not math.isfinite(c):
            raise r.err(f"map.command[{j}]", f"expected a finite number, got {c!r}")
        cmd.append(float(c))
    if any(b <= a for a, b in zip(cmd, cmd[1:], strict=False)):
        raise r.err("map.command", f"must be strictly increasing, got {cmd}")
    return CommandMap(tuple(cmd), value)


def _coefficients(r: Reader) -> tuple[CoefficientPrior, ...]:
    table = r.node("coefficients")
    if not isinstance(table, dict) or not table:
        raise r.err("coefficients", "expected a non-empty mapping")
    out = []
    for name in table:
        key = f"coefficients.{name}"
        r.extra_meta[key] = COEFFICIENT_META
        value = r.number(key, COEFFICIENT_UNITS)
        sigma = r.node(key).get("sigma")
        if isinstance(sigma, bool) or not isinstance(sigma, int | float) or not sigma >= 0:
            raise r.err(key, f"'sigma' must be a non-negative number, got {sigma!r}")
        sign = r.node(key).get("sign", 0)
        if sign not in (-1, 0, 1) or isinstance(sign, bool):
            raise r.err(key, f"'sign' must be -1, 0 or 1, got {sign!r}")
        if sign * value < 0:
            raise r.err(key, f"a-priori value {value} contradicts its 'sign' {sign}")
        out.append(CoefficientPrior(str(name), value, float(sigma), int(sign)))
    return tuple(out)


def generic_coefficients(kind: str) -> tuple[CoefficientPrior, ...]:
    """The generic a-priori coefficients of platform ``kind``: the ``coefficients`` section of
    the shipped reference configuration of that kind (``configs/tp2.yaml`` for
    ``conventional``, ``configs/concordes.yaml`` for ``delta``: published small-UAV sets with
    50-100 % sigmas). A config without a ``coefficients`` section uses them."""
    path = CONFIG_DIR / f"{KIND_MODELS[kind]}.yaml"
    data = yaml.safe_load(path.read_text())
    return _coefficients(Reader(str(path), data))


#: noise keys of each sensor section and their units
SENSOR_NOISE: dict[str, dict[str, str]] = {
    "imu": {"sigma_f": "m/s^2", "model_sigma_f": "m/s^2", "sigma_w": "rad/s"},
    "gnss_pos": {"sigma_ned": "m"},
    "gnss_vel": {"sigma_n": "m/s"},
    "baro": {"sigma_m": "m"},
    "airspeed": {"sigma_mps": "m/s"},
    "rpm": {"sigma_rpm": "rev/min"},
}
#: optional noise keys (read into ``SensorConfig.noise`` when present)
SENSOR_NOISE_OPTIONAL: dict[str, dict[str, str]] = {
    "baro": {"bias_sigma_m": "m", "bias_random_walk": "m/sqrt(s)"},  # baro offset state
}
#: optional measuring ranges (``SensorConfig.limits``; applied at decode, ``shared/limits.py``)
SENSOR_LIMITS: dict[str, dict[str, str]] = {
    "imu": {"accel_full_scale": "m/s^2", "gyro_full_scale": "rad/s"},
}


def _sensors(r: Reader) -> dict[str, SensorConfig]:
    out = {}
    for name, noise_keys in SENSOR_NOISE.items():
        base = f"sensors.{name}"
        enabled = r.boolean(f"{base}.enabled") if r.has(f"{base}.enabled") else True
        noise = {nk: r.numbers(f"{base}.{nk}", unit, None) for nk, unit in noise_keys.items()}
        for nk, unit in SENSOR_NOISE_OPTIONAL.get(name, {}).items():
            if r.has(f"{base}.{nk}"):
                noise[nk] = r.numbers(f"{base}.{nk}", unit, None)
        limits = {
            k: r.number(f"{base}.{k}", unit)
            for k, unit in SENSOR_LIMITS.get(name, {}).items()
            if r.has(f"{base}.{k}")
        }
        out[name] = SensorConfig(
            name=name,
            enabled=enabled,
            period_s=r.number(f"{base}.period_s", "s"),
            wait_s=r.number(f"{base}.wait_s", "s"),
            gate=r.number(f"{base}.gate", "-"),
            noise=noise,
            limits=limits,
        )
    return out


def _filter(r: Reader) -> FilterConfig:
    pn = "filter.process_noise"
    return FilterConfig(
        period_s=r.number("filter.period_s", "s"),
        reduce_after_s=r.number("filter.reduce_after_s", "s"),
        retention_s=r.number("filter.retention_s", "s"),
        buffer_capacity=r.integer("filter.buffer_capacity", "samples"),
        process_noise=ProcessNoise(
            force=r.number(f"{pn}.force", "m/s^2/sqrt(Hz)"),
            moment=r.number(f"{pn}.moment", "rad/s^2/sqrt(Hz)"),
            wind=r.number(f"{pn}.wind", "m/s/sqrt(s)"),
            coef_rel=r.number(f"{pn}.coef_rel", "1/sqrt(s)"),
            bias_f=r.number(f"{pn}.bias_f", "m/s^2/sqrt(s)"),
            bias_w=r.number(f"{pn}.bias_w", "rad/s/sqrt(s)"),
        ),
        init_wind_sigma=r.number("filter.init.wind_sigma", "m/s"),
        init_omega_sigma=r.number("filter.init.omega_sigma", "rad/s"),
    )


def _inertia(r: Reader) -> tuple[tuple[float, float, float], ...]:
    g = {k: r.number(f"airframe.{k}", "kg m^2") for k in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")}
    tensor = (
        (g["Ixx"], -g["Ixy"], -g["Ixz"]),
        (-g["Ixy"], g["Iyy"], -g["Iyz"]),
        (-g["Ixz"], -g["Iyz"], g["Izz"]),
    )
    if np.min(np.linalg.eigvalsh(np.array(tensor))) <= 0.0:
        raise r.err("airframe.I**", "inertia tensor is not positive definite")
    return tensor


def _kind(r: Reader, name: str) -> str:
    """``platform.kind`` (``conventional``/``delta``, or the model names ``tp2``/``concordes``
    for them); absent: the kind of the shipped config of that name (``tp2``, ``concordes``)."""
    if not r.has("platform.kind"):
        if name in KIND_ALIASES:
            return KIND_ALIASES[name]
        raise r.err(
            "platform.kind",
            f"missing key: the kind of airframe model, one of {', '.join(PLATFORM_KINDS)} "
            f"(or {', '.join(KIND_ALIASES)})",
        )
    kind = r.string("platform.kind", PLATFORM_KINDS + tuple(KIND_ALIASES))
    return KIND_ALIASES.get(kind, kind)


def parse_platform_config(data: Any, path: str = "<memory>") -> PlatformConfig:
    """Validate a parsed YAML tree into a :class:`PlatformConfig`: every key is read with its
    unit, a key the loader does not know is an error (:meth:`Reader.check_unknown`)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping")
    r = Reader(path, data)
    if r.has("schema") and r.node("schema") != SCHEMA:
        raise r.err("schema", f"this loader reads schema {SCHEMA}, got {data['schema']!r}")
    name = r.string("platform.name")
    kind = _kind(r, name)
    has_coef = r.has("coefficients")
    cfg = PlatformConfig(
        path=path,
        name=name,
        kind=kind,
        mass=r.number("airframe.mass", "kg"),
        inertia=_inertia(r),
        S=r.number("airframe.S", "m^2"),
        b=r.number("airframe.b", "m"),
        c=r.number("airframe.c", "m"),
        D=r.number("airframe.D", "m"),
        rho=r.number("atmosphere.rho", "kg/m^3"),
        actuators=_actuators(r),
        coefficients=_coefficients(r) if has_coef else generic_coefficients(kind),
        r_bI=_vec3(r, "lever_arms.r_bI"),
        r_bG=_vec3(r, "lever_arms.r_bG"),
        r_bP=_vec3(r, "lever_arms.r_bP"),
        sensors=_sensors(r),
        filter=_filter(r),
        tuning=parse_tuning(r),
        coefficients_source="config" if has_coef else "generic",
        atmosphere=r.string("atmosphere.model", ATMOSPHERES)
        if r.has("atmosphere.model")
        else "constant",
    )
    r.check_unknown()
    return _physical(cfg)


def _physical(cfg: PlatformConfig) -> PlatformConfig:
    """Physical limits checked in code, whatever optional ``min``/``max`` the YAML gives:
    positive mass, geometry, air density and time constants (the inertia tensor's positive
    definiteness is checked by ``_inertia``), positive periods, non-negative noise."""
    where = cfg.path
    positive = {
        "airframe.mass": cfg.mass, "airframe.S": cfg.S, "airframe.b": cfg.b,
        "airframe.c": cfg.c, "airframe.D": cfg.D, "atmosphere.rho": cfg.rho,
        "filter.period_s": cfg.filter.period_s, "filter.retention_s": cfg.filter.retention_s,
    }  # fmt: skip
    for i, a in enumerate(cfg.actuators):
        positive[f"actuators[{i}].tau"] = a.tau
    for name, sc in cfg.sensors.items():
        positive[f"sensors.{name}.period_s"] = sc.period_s
    for key, v in positive.items():
        if not v > 0.0:
            raise ConfigError(f"{where}: {key}: must be > 0, got {v}")
    for name, sc in cfg.sensors.items():
        for nk, vals in sc.noise.items():
            if any(x < 0.0 for x in vals):
                raise ConfigError(f"{where}: sensors.{name}.{nk}: must be >= 0, got {vals}")
        if sc.wait_s < 0.0:
            raise ConfigError(f"{where}: sensors.{name}.wait_s: must be >= 0, got {sc.wait_s}")
    if cfg.filter.buffer_capacity < 1:
        raise ConfigError(f"{where}: filter.buffer_capacity: must be >= 1")
    return cfg


def resolve_config_path(name_or_path: str | Path) -> Path:
    """A platform name (``tp2``, ``concordes``) or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    return CONFIG_DIR / f"{name_or_path}.yaml"


def load_platform_config(name_or_path: str | Path) -> PlatformConfig:
    """Load and validate a platform YAML (a path, or a name under ``configs/``)."""
    path = resolve_config_path(name_or_path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: invalid YAML: {exc}") from exc
    return parse_platform_config(data, str(path))
