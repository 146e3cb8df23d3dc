"""Platform configuration: YAML validated into typed, frozen objects at start-up.

Every leaf entry of a platform YAML is a mapping ``{value, unit, description, source}`` with
optional ``min``/``max`` bounds (coefficients also carry ``sigma``). :func:`load_platform_config`
checks presence, type and bounds of every key it needs and raises :class:`ConfigError` naming the
file and the dotted key path on the first problem. Units are SI (see ``docs/conventions.md``).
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

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
PLATFORM_KINDS = ("conventional", "delta")


class ConfigError(ValueError):
    """A configuration file that is missing a key, has a mistyped or out-of-range value."""


@dataclass(frozen=True)
class ActuatorConfig:
    """One actuator of eq. (5): ``a_dot = (gain * u + offset - a) / tau``."""

    name: str  #: state name in the generated layout (``n``, ``da``, ...)
    command: str  #: the autopilot command channel that drives it (``throttle``, ...)
    tau: float  #: time constant [s]
    gain: float  #: state per unit command
    offset: float  #: state at zero command
    sigma: float  #: process noise density of the actuator state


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
    extra: Mapping[str, Any] = field(default_factory=dict)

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


class _Reader:
    """Reads typed leaves from a parsed YAML tree, naming file and key on error."""

    def __init__(self, path: str, root: Any) -> None:
        self.path = path
        self.root = root

    def err(self, key: str, what: str) -> ConfigError:
        return ConfigError(f"{self.path}: {key}: {what}")

    def node(self, key: str) -> Any:
        cur = self.root
        for part in key.split("."):
            if not isinstance(cur, dict) or part not in cur:
                raise self.err(key, "missing key")
            cur = cur[part]
        return cur

    def has(self, key: str) -> bool:
        try:
            self.node(key)
        except ConfigError:
            return False
        return True

    def leaf(self, key: str) -> tuple[Any, dict[str, Any]]:
        n = self.node(key)
        if not isinstance(n, dict) or "value" not in n:
            raise self.err(key, "expected a mapping with 'value', 'unit', 'description'")
        for meta in ("unit", "description"):
            if meta not in n:
                raise self.err(key, f"missing '{meta}'")
        return n["value"], n

    def _bounded(self, key: str, x: float, n: dict[str, Any]) -> float:
        if not math.isfinite(x):
            raise self.err(key, f"non-finite value {x}")
        lo, hi = n.get("min"), n.get("max")
        if lo is not None and x < float(lo):
            raise self.err(key, f"value {x} below minimum {lo}")
        if hi is not None and x > float(hi):
            raise self.err(key, f"value {x} above maximum {hi}")
        return x

    def number(self, key: str) -> float:
        v, n = self.leaf(key)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.err(key, f"expected a number, got {type(v).__name__} {v!r}")
        return self._bounded(key, float(v), n)

    def integer(self, key: str) -> int:
        v, n = self.leaf(key)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(key, f"expected an integer, got {v!r}")
        return int(self._bounded(key, float(v), n))

    def boolean(self, key: str) -> bool:
        v, _ = self.leaf(key)
        if not isinstance(v, bool):
            raise self.err(key, f"expected true/false, got {v!r}")
        return v

    def vector(self, key: str, size: int | None = 3) -> tuple[float, ...]:
        v, n = self.leaf(key)
        if not isinstance(v, list) or (size is not None and len(v) != size):
            raise self.err(key, f"expected a list of {size} numbers, got {v!r}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, int | float):
                raise self.err(f"{key}[{i}]", f"expected a number, got {x!r}")
            out.append(self._bounded(f"{key}[{i}]", float(x), n))
        return tuple(out)

    def string(self, key: str, choices: tuple[str, ...] | None = None) -> str:
        v = self.node(key)
        if not isinstance(v, str):
            raise self.err(key, f"expected a string, got {v!r}")
        if choices and v not in choices:
            raise self.err(key, f"must be one of {choices}, got {v!r}")
        return v


def _vec3(r: _Reader, key: str) -> tuple[float, float, float]:
    v = r.vector(key, 3)
    return (v[0], v[1], v[2])


def _actuators(r: _Reader) -> tuple[ActuatorConfig, ...]:
    items = r.node("actuators")
    if not isinstance(items, list) or not items:
        raise r.err("actuators", "expected a non-empty list")
    out = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise r.err(f"actuators[{i}]", "expected a mapping")
        sub = _Reader(r.path, item)
        try:
            out.append(
                ActuatorConfig(
                    name=sub.string("name"),
                    command=sub.string("command"),
                    tau=sub.number("tau"),
                    gain=sub.number("gain"),
                    offset=sub.number("offset"),
                    sigma=sub.number("sigma"),
                )
            )
        except ConfigError as exc:
            msg = str(exc).replace(f"{r.path}: ", f"{r.path}: actuators[{i}].", 1)
            raise ConfigError(msg) from None
    return tuple(out)


def _coefficients(r: _Reader) -> tuple[CoefficientPrior, ...]:
    table = r.node("coefficients")
    if not isinstance(table, dict) or not table:
        raise r.err("coefficients", "expected a non-empty mapping")
    out = []
    for name in table:
        key = f"coefficients.{name}"
        value = r.number(key)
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


_SENSOR_NOISE_KEYS = {
    "imu": ("sigma_f", "sigma_w"),
    "gnss_pos": ("sigma_ned",),
    "gnss_vel": ("sigma_n",),
    "baro": ("sigma_m",),
    "airspeed": ("sigma_mps",),
    "rpm": ("sigma_rpm",),
}


def _sensors(r: _Reader) -> dict[str, SensorConfig]:
    out = {}
    for name, noise_keys in _SENSOR_NOISE_KEYS.items():
        base = f"sensors.{name}"
        enabled = r.boolean(f"{base}.enabled") if r.has(f"{base}.enabled") else True
        noise: dict[str, tuple[float, ...]] = {}
        for nk in noise_keys:
            v, _ = r.leaf(f"{base}.{nk}")
            noise[nk] = (
                r.vector(f"{base}.{nk}", None)
                if isinstance(v, list)
                else (r.number(f"{base}.{nk}"),)
            )
        out[name] = SensorConfig(
            name=name,
            enabled=enabled,
            period_s=r.number(f"{base}.period_s"),
            wait_s=r.number(f"{base}.wait_s"),
            gate=r.number(f"{base}.gate"),
            noise=noise,
        )
    return out


def _filter(r: _Reader) -> FilterConfig:
    pn = "filter.process_noise"
    return FilterConfig(
        period_s=r.number("filter.period_s"),
        reduce_after_s=r.number("filter.reduce_after_s"),
        retention_s=r.number("filter.retention_s"),
        buffer_capacity=r.integer("filter.buffer_capacity"),
        process_noise=ProcessNoise(
            force=r.number(f"{pn}.force"),
            moment=r.number(f"{pn}.moment"),
            wind=r.number(f"{pn}.wind"),
            coef_rel=r.number(f"{pn}.coef_rel"),
            bias_f=r.number(f"{pn}.bias_f"),
            bias_w=r.number(f"{pn}.bias_w"),
        ),
        init_wind_sigma=r.number("filter.init.wind_sigma"),
        init_omega_sigma=r.number("filter.init.omega_sigma"),
    )


def _inertia(r: _Reader) -> tuple[tuple[float, float, float], ...]:
    g = {k: r.number(f"airframe.{k}") for k in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")}
    tensor = (
        (g["Ixx"], -g["Ixy"], -g["Ixz"]),
        (-g["Ixy"], g["Iyy"], -g["Iyz"]),
        (-g["Ixz"], -g["Iyz"], g["Izz"]),
    )
    if np.min(np.linalg.eigvalsh(np.array(tensor))) <= 0.0:
        raise r.err("airframe.I**", "inertia tensor is not positive definite")
    return tensor


def parse_platform_config(data: Any, path: str = "<memory>") -> PlatformConfig:
    """Validate a parsed YAML tree into a :class:`PlatformConfig`."""
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping")
    r = _Reader(path, data)
    return _physical(PlatformConfig(
        path=path,
        name=r.string("platform.name"),
        kind=r.string("platform.kind", PLATFORM_KINDS),
        mass=r.number("airframe.mass"),
        inertia=_inertia(r),
        S=r.number("airframe.S"),
        b=r.number("airframe.b"),
        c=r.number("airframe.c"),
        D=r.number("airframe.D"),
        rho=r.number("atmosphere.rho"),
        actuators=_actuators(r),
        coefficients=_coefficients(r),
        r_bI=_vec3(r, "lever_arms.r_bI"),
        r_bG=_vec3(r, "lever_arms.r_bG"),
        r_bP=_vec3(r, "lever_arms.r_bP"),
        sensors=_sensors(r),
        filter=_filter(r),
    ))  # fmt: skip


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
