"""``identify``: input checks, preprocessing, joint fit and reports in one call."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from vdm_estimator.config import (
    CoefficientPrior,
    ConfigError,
    PlatformConfig,
    parse_platform_config,
    resolve_config_path,
)
from vdm_estimator.identify.preprocess import FlightInputs, IdentificationError, prepare
from vdm_estimator.identify.regressors import model_for
from vdm_estimator.identify.report import (
    CoefReport,
    coefficient_reports,
    coefficients_yaml,
    text_report,
)
from vdm_estimator.identify.solver import FitResult, fit
from vdm_estimator.identify.validate import Validation, apply, validate

GEOMETRY_KEYS = ("mass", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz", "S", "b", "c", "D")
PLACEHOLDER = "placeholder_coefficients"


@dataclass
class Identification:
    """Result: the fit, per-coefficient verdicts, the text report and the YAML section."""

    fit: FitResult
    coefficients: list[CoefReport]
    report: str
    yaml_text: str
    window: tuple[float, float]
    validation: Validation | None = None  #: the predictive validation (:func:`validated`)
    sigma_floor: float = 0.2  #: as :func:`identify` was called (to rewrite the section)


def load_identification_config(name_or_path: str | Path) -> PlatformConfig:
    """A platform config for identification: geometry, mass and inertia are required; the
    ``coefficients`` section may be missing (a new airframe). The typed loader then gives the
    kind's generic priors (``config.generic_coefficients``); identification uses no prior for
    them: they become placeholders of the kind's model (reported as having no a-priori value),
    keeping the generic priors' ``sign`` constraints."""
    path = resolve_config_path(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise IdentificationError(f"{path}: cannot read platform config: {exc}") from exc
    if not isinstance(raw, dict):
        raise IdentificationError(f"{path}: platform config must be a mapping")
    air = raw.get("airframe") or {}
    missing = [f"airframe.{k}" for k in GEOMETRY_KEYS if k not in air]
    if "atmosphere" not in raw:
        missing.append("atmosphere.rho")
    if missing:
        raise IdentificationError(
            f"{path}: config lacks geometry/mass/inertia needed by identification: "
            f"{', '.join(missing)}"
        )
    try:
        cfg = parse_platform_config(raw, str(path))
    except ConfigError as exc:
        raise IdentificationError(str(exc)) from exc
    placeholders: list[str] = []
    if cfg.coefficients_source == "generic":
        try:
            names = model_for(cfg.kind).all_names
        except ValueError as exc:
            raise IdentificationError(f"{path}: platform.kind: {exc}") from None
        signs = {c.name: c.sign for c in cfg.coefficients}  # the kind's physical signs
        cfg = dataclasses.replace(
            cfg,
            coefficients=tuple(CoefficientPrior(n, 0.0, 0.0, signs.get(n, 0)) for n in names),
        )
        placeholders = list(names)
    return dataclasses.replace(cfg, extra={PLACEHOLDER: tuple(placeholders)})


def check_inputs(
    fi: FlightInputs, window: tuple[float, float], min_duration_s: float, min_gnss: int = 10
) -> None:
    """Bad-input checks: GNSS present, window long enough, manoeuvres flown."""
    lo, hi = window
    n_gnss = int(np.count_nonzero((fi.gnss_t >= lo) & (fi.gnss_t <= hi)))
    if n_gnss < min_gnss:
        raise IdentificationError(
            f"{fi.label}: only {n_gnss} GNSS fixes in the window [{lo:.1f}, {hi:.1f}] s; "
            f"identification needs a flight with GNSS (at least {min_gnss} fixes)"
        )
    if hi - lo < min_duration_s:
        raise IdentificationError(
            f"{fi.label}: window [{lo:.1f}, {hi:.1f}] s is {hi - lo:.1f} s long; "
            f"identification needs at least {min_duration_s:.0f} s of flight"
        )
    sel = (fi.t_imu >= lo) & (fi.t_imu <= hi)
    csel = (fi.cmd_t >= lo) & (fi.cmd_t <= hi)
    rate_std = float(np.max(np.std(fi.w_imu[sel], axis=0))) if np.any(sel) else 0.0
    surf = fi.u[csel, 1:]
    cmd_std = float(np.max(np.std(surf, axis=0))) if surf.size else 0.0
    if rate_std < 0.02 and cmd_std < 0.01:
        raise IdentificationError(
            f"{fi.label}: no manoeuvres in [{lo:.1f}, {hi:.1f}] s "
            f"(body-rate std {rate_std:.4f} rad/s, "
            f"surface-command std {cmd_std:.4f}); fly level flight at several speeds, orbits and "
            "figure-eights with control doublets"
        )


def flight_window(fi: FlightInputs, window: tuple[float, float] | None) -> tuple[float, float]:
    """The window clipped to the data present (seconds after the flight start)."""
    lo = max(
        float(fi.t_imu[0]), float(fi.nav_t[0]), float(fi.cmd_t[0]) if fi.cmd_t.size else -np.inf
    )
    hi = min(float(fi.t_imu[-1]), float(fi.nav_t[-1]))
    if window is not None:
        lo, hi = max(lo, window[0]), min(hi, window[1])
    if hi <= lo:
        raise IdentificationError(
            f"{fi.label}: window {window} has no data (flight {lo:.1f}..{hi:.1f} s)"
        )
    return lo, hi


def identify(
    fi: FlightInputs,
    cfg: PlatformConfig,
    window: tuple[float, float] | None = None,
    *,
    min_duration_s: float = 30.0,
    wind_segment_s: float = 120.0,
    actuator_source: str = "commands",
    rel_limit: float = 0.5,
    use_prior: bool = True,
    nuisance: bool = True,
    sigma_floor: float = 0.2,
    air: str = "accelerometer",
) -> Identification:
    """Identify the coefficients of ``cfg``'s platform kind and the wind from a flight.

    With ``use_prior`` the config's a-priori coefficients (value, sigma) act as a Gaussian
    prior (placeholders of a config without coefficients never do).  With ``nuisance`` the
    terms the VDM lacks are fitted alongside (coefficients comparable with the airframe's
    true derivatives); without, the coefficients are the VDM's best predictor on its own.
    ``air``: the moment equations' air data (``accelerometer``, ``segment`` or ``reference``,
    :func:`vdm_estimator.identify.solver.fit`)."""
    model = model_for(cfg.kind)
    if not nuisance:
        model = dataclasses.replace(model, nuisance={g: () for g in model.nuisance})
    if fi.u.ndim != 2 or fi.u.shape[1] != model.n_act:
        raise IdentificationError(
            f"{fi.label}: commands have shape {fi.u.shape}, platform kind {cfg.kind!r} "
            f"needs {model.n_act} channels"
        )
    win = flight_window(fi, window)
    check_inputs(fi, win, min_duration_s)
    s = prepare(fi, cfg, win, actuator_source=actuator_source)
    skip = set(cfg.extra.get(PLACEHOLDER, ()))
    prior = {
        c.name: (c.value, c.sigma) for c in cfg.coefficients if c.name not in skip and c.sigma > 0
    }
    res = fit(
        s, cfg, model, wind_segment_s=wind_segment_s, prior=prior if use_prior else None, air=air
    )
    reps = coefficient_reports(res, cfg, rel_limit)
    label = Path(fi.label).name
    return Identification(
        res,
        reps,
        text_report(res, reps, label),
        coefficients_yaml(reps, cfg, label, sigma_floor=sigma_floor),
        win,
        sigma_floor=sigma_floor,
    )


def validated(
    ident: Identification, flight: str | Path, config: str | Path, cfg: PlatformConfig
) -> Identification:
    """``ident`` checked by navigation (:mod:`vdm_estimator.identify.validate`): when the
    identified set does not navigate the validation outages better than the priors of
    ``config`` (``cfg`` its identification view), every identified coefficient is written at its
    prior. Without an identified coefficient there is nothing to compare (not run)."""
    if not any(r.written == "identified" for r in ident.coefficients):
        v = Validation((), note="no coefficient identified: the section is the priors")
    else:
        v = validate(flight, config, ident.yaml_text, ident.window)
    reps = apply(ident.coefficients, v)
    label = Path(str(flight)).name
    return dataclasses.replace(
        ident,
        coefficients=reps,
        report=text_report(ident.fit, reps, label) + "\n" + v.summary(),
        yaml_text=coefficients_yaml(reps, cfg, label, sigma_floor=ident.sigma_floor),
        validation=v,
    )
