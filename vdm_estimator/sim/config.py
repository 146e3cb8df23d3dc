"""Loading of the simulator's YAML (``configs/sim/``): truth models, IMU and other sensor models.

Errors name the file and the key. The truth model becomes the flat parameter array ``P`` of
:mod:`vdm_estimator.sim.layout`; :func:`perturb` applies the seeded coefficient change that makes
the truth differ from the a-priori values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vdm_estimator.sim import layout as L  # noqa: N812

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "sim"
PLATFORMS = ("tp2", "concordes")
IMU_MODELS = ("stim318", "mems")

#: aerodynamic coefficients changed one by one by :func:`perturb` (blending shape stays)
PERTURBED: tuple[str, ...] = tuple(
    n for n in L.P_NAMES[L.CL0 : L.CNDR + 1] if n not in ("M_blend", "alpha0")
)
#: propeller polynomials, each scaled by one common factor (keeps the zero crossings of C_T and
#: C_Q, so a windmilling propeller never produces thrust)
PROP_GROUPS: tuple[tuple[str, ...], ...] = (("CT0", "CT1", "CT2"), ("CQ0", "CQ1", "CQ2"))


class SimConfigError(ValueError):
    """A simulator configuration file is missing, malformed or out of range."""


@dataclass(frozen=True)
class TruthModel:
    """A platform's truth model. ``P``: flat parameters (NP,); lever arms body [m]."""

    platform: str
    kind: str
    P: np.ndarray
    r_bI: np.ndarray
    r_bG: np.ndarray
    r_bP: np.ndarray
    airspeed: float
    height_agl: float
    gains: dict[str, float]
    fraction: float
    airframe_seed: int
    source: str
    n_actuators: int = field(default=4)

    def param(self, name: str) -> float:
        """One truth parameter by its :data:`layout.P_NAMES` name."""
        return float(self.P[L.P_INDEX[name]])


def load_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping; errors name the file."""
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError as exc:
        raise SimConfigError(f"{path}: file not found") from exc
    except yaml.YAMLError as exc:
        raise SimConfigError(f"{path}: invalid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise SimConfigError(f"{path}: expected a mapping at top level")
    return data


def need(d: dict[str, Any], key: str, where: str) -> Any:
    """``d[key]`` or a :class:`SimConfigError` naming ``where.key``."""
    if not isinstance(d, dict) or key not in d:
        raise SimConfigError(f"{where}: missing key {key!r}")
    return d[key]


def num(
    d: dict[str, Any], key: str, where: str, lo: float = -math.inf, hi: float = math.inf
) -> float:
    """A finite number ``d[key]`` within ``[lo, hi]``."""
    v = need(d, key, where)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise SimConfigError(f"{where}.{key}: expected a finite number, got {v!r}")
    if not lo <= float(v) <= hi:
        raise SimConfigError(f"{where}.{key}: {v} outside [{lo}, {hi}]")
    return float(v)


def vec(d: dict[str, Any], key: str, where: str, n: int = 3) -> np.ndarray:
    """A list of ``n`` finite numbers ``d[key]``."""
    v = need(d, key, where)
    if not isinstance(v, list) or len(v) != n:
        raise SimConfigError(f"{where}.{key}: expected a list of {n} numbers, got {v!r}")
    return np.array([num({"x": x}, "x", f"{where}.{key}[{i}]") for i, x in enumerate(v)])


def load_truth(platform: str, path: Path | None = None) -> TruthModel:
    """Load ``configs/sim/<platform>.yaml`` (or ``path``) into a :class:`TruthModel`."""
    if path is None:
        if platform not in PLATFORMS:
            raise SimConfigError(f"unknown platform {platform!r}; known: {', '.join(PLATFORMS)}")
        path = CONFIG_DIR / f"{platform}.yaml"
    d = load_yaml(path)
    w = str(path)
    kind = need(d, "kind", w)
    if kind not in ("conventional", "delta"):
        raise SimConfigError(f"{w}.kind: expected 'conventional' or 'delta', got {kind!r}")
    P = np.zeros(L.NP)
    af = need(d, "airframe", w)
    for k, name in (("mass", "mass"), ("Jx", "Jx"), ("Jy", "Jy"), ("Jz", "Jz"), ("S", "S")):
        P[L.P_INDEX[name]] = num(af, k, f"{w}.airframe", 1e-6)
    P[L.JXZ] = num(af, "Jxz", f"{w}.airframe")
    P[L.B_SPAN] = num(af, "b", f"{w}.airframe", 1e-3)
    P[L.C_CHORD] = num(af, "c", f"{w}.airframe", 1e-3)
    P[L.D_PROP] = num(af, "D", f"{w}.airframe", 1e-3)
    P[L.RHO0] = num(d, "rho0", w, 0.1, 2.0)
    aero = need(d, "aero", w)
    for name in L.P_NAMES[L.CL0 : L.CNDR + 1]:
        P[L.P_INDEX[name]] = num(aero, name, f"{w}.aero")
    pr = need(d, "propulsion", w)
    for name in ("CT0", "CT1", "CT2", "CQ0", "CQ1", "CQ2"):
        P[L.P_INDEX[name]] = num(pr, name, f"{w}.propulsion")
    P[L.KQ] = 60.0 / (2.0 * math.pi * num(pr, "KV_rpm_per_V", f"{w}.propulsion", 1.0))
    P[L.R_MOTOR] = num(pr, "R_motor", f"{w}.propulsion", 1e-4)
    P[L.I0] = num(pr, "i0", f"{w}.propulsion", 0.0)
    P[L.V_MAX] = num(pr, "V_max", f"{w}.propulsion", 0.1)
    P[L.J_ROTOR] = num(pr, "J_rotor", f"{w}.propulsion", 1e-7)
    ac = need(d, "actuators", w)
    P[L.TAU_SERVO] = num(ac, "tau_servo", f"{w}.actuators", 1e-3, 1.0)
    P[L.RATE_SERVO] = num(ac, "rate_servo", f"{w}.actuators", 0.1)
    P[L.DEFL_MAX] = num(ac, "defl_max", f"{w}.actuators", 0.01, 1.5)
    P[L.OFF_1 : L.OFF_3 + 1] = vec(ac, "offsets", f"{w}.actuators")
    P[L.DELTA_WING] = 1.0 if kind == "delta" else 0.0
    la = need(d, "lever_arms", w)
    r_bI = vec(la, "r_bI", f"{w}.lever_arms")
    P[L.RIX : L.RIZ + 1] = r_bI
    pt = need(d, "perturbation", w)
    cr = need(d, "cruise", w)
    ap = need(d, "autopilot", w)
    gains = {k: num(ap, k, f"{w}.autopilot") for k in ap}
    for k in L.AP_NAMES[L.A_K_CHI :]:
        if k not in ("loop_leg",) and k not in gains:
            raise SimConfigError(f"{w}.autopilot: missing key {k!r}")
    return TruthModel(
        platform=str(need(d, "platform", w)),
        kind=kind,
        P=P,
        r_bI=r_bI,
        r_bG=vec(la, "r_bG", f"{w}.lever_arms"),
        r_bP=vec(la, "r_bP", f"{w}.lever_arms"),
        airspeed=num(cr, "airspeed", f"{w}.cruise", 3.0, 100.0),
        height_agl=num(cr, "height_agl", f"{w}.cruise", 10.0, 5000.0),
        gains=gains,
        fraction=num(pt, "fraction", f"{w}.perturbation", 0.0, 0.45),
        airframe_seed=int(num(pt, "airframe_seed", f"{w}.perturbation", 0)),
        source=w,
        n_actuators=3 if kind == "delta" else 4,
    )


#: largest coefficient error fraction :func:`perturb` accepts (``--coef-error``)
MAX_FRACTION = 1.0
#: up to this fraction the factor is linear, ``1 + f z`` (the configured default regime)
LINEAR_MAX = 0.45


def coefficient_factors(f: float, z: np.ndarray) -> np.ndarray:
    """Multiplicative coefficient factors for fraction ``f`` and clipped normals ``z``.

    ``1 + f z`` for ``f <= LINEAR_MAX`` (signs kept since ``|z| <= 2``); above, the sign-keeping
    form ``(1 + f |z|) ** sign(z)`` (identical for ``z >= 0``, ``1 / (1 + f |z|)`` below), so a
    100 % error multiplies or divides a coefficient by ``1 + |z|``."""
    if f <= LINEAR_MAX:
        return np.asarray(1.0 + f * z)
    return np.asarray((1.0 + f * np.abs(z)) ** np.sign(z))


def perturb(
    model: TruthModel, fraction: float | None = None, seed: int | None = None
) -> TruthModel:
    """Multiply each coefficient of :data:`PERTURBED` (and each group of :data:`PROP_GROUPS`) by
    :func:`coefficient_factors` of ``fraction`` and z ~ N(0, 1) clipped to +/-2.
    Deterministic in ``seed`` (default: the model's ``airframe_seed``); the same z for every
    fraction, so a larger fraction moves the same coefficients further the same way."""
    f = model.fraction if fraction is None else fraction
    if not 0.0 <= f <= MAX_FRACTION:
        raise SimConfigError(f"perturbation fraction {f} outside [0, {MAX_FRACTION}]")
    rng = np.random.default_rng(model.airframe_seed if seed is None else seed)
    z = np.clip(rng.standard_normal(len(PERTURBED) + len(PROP_GROUPS)), -2.0, 2.0)
    k = coefficient_factors(f, z)
    P = model.P.copy()
    for name, ki in zip(PERTURBED, k, strict=False):
        P[L.P_INDEX[name]] *= ki
    for group, ki in zip(PROP_GROUPS, k[len(PERTURBED) :], strict=True):
        for name in group:
            P[L.P_INDEX[name]] *= ki
    return replace(model, P=P, fraction=f)


def load_imu(name_or_path: str) -> dict[str, Any]:
    """IMU error model: ``stim318``, ``mems`` or a YAML path. Checked for required keys."""
    path = (
        CONFIG_DIR / f"imu_{name_or_path}.yaml"
        if name_or_path in IMU_MODELS
        else Path(name_or_path)
    )
    d = load_yaml(path)
    w = str(path)
    num(d, "rate_hz", w, 50.0, 2000.0)
    for grp, keys in (
        ("gyro", ("arw_deg_per_sqrt_h", "bias_instability_deg_per_h", "bias_tau_s",
                  "turn_on_sigma_deg_per_h", "rate_random_walk_deg_per_h_per_sqrt_h",
                  "scale_factor_sigma_ppm")),
        ("accel", ("vrw_m_per_s_per_sqrt_h", "bias_instability_mg", "bias_tau_s",
                   "turn_on_sigma_mg", "random_walk_mg_per_sqrt_h", "scale_factor_sigma_ppm")),
        ("vibration", ("accel_broadband_m_s2", "accel_tone_m_s2", "gyro_broadband_rad_s",
                       "blades")),
    ):  # fmt: skip
        g = need(d, grp, w)
        for k in keys:
            num(g, k, f"{w}.{grp}", 0.0)
    return d


def load_sensors(path: Path | None = None) -> dict[str, Any]:
    """Non-IMU sensor, clock and latency settings (``configs/sim/sensors.yaml``)."""
    p = CONFIG_DIR / "sensors.yaml" if path is None else path
    d = load_yaml(p)
    for grp in ("gnss", "baro", "airspeed", "rpm", "autopilot_clock", "time_sync", "reference"):
        num(need(d, grp, str(p)), "rate_hz", f"{p}.{grp}", 0.01, 2000.0)
    return d
