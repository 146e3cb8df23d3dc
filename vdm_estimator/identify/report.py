"""Fit report, excitation analysis and the output YAML section.

A coefficient is *not determined* when its 1-sigma is larger than ``rel_limit`` times its
magnitude, or (when the config gives an a-priori sigma) when the flight did not at least halve
the a-priori sigma; an estimate on the wrong side of its config ``sign`` is *sign violated*.
Both keep the config's a-priori value and sigma in the written section.  The manoeuvres that excite
each term follow Laupre and Skaloud (2020): a combination of level flight at several speeds,
orbits and figure-eights, plus control doublets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import yaml

from vdm_estimator.config import (
    CONFIG_DIR,
    KIND_MODELS,
    CoefficientPrior,
    ConfigError,
    PlatformConfig,
    generic_coefficients,
)
from vdm_estimator.identify.airdata import MIN_RELIABILITY
from vdm_estimator.identify.solver import FitResult

#: Coefficients that scale with an angle whose inertial estimate turbulence corrupts: the force
#: slope (attenuated, errors in variables) and the moment derivatives the accelerometer air data
#: measure relative to it.
ANGLE_DEPENDENT: dict[str, tuple[str, ...]] = {
    "alpha": ("C_Fz_alpha", "C_My_alpha", "C_Fz1", "C_Fz0", "C_My1", "C_My0"),
    "beta": ("C_Fy1", "C_Fy_beta", "C_Mx_beta", "C_Mz_beta"),
}
#: in turbulence, an equation explaining less determines none of its coefficients (in calm
#: air a low explained variance is a small signal, which the sigmas already reflect)
MIN_EXPLAINED = 0.5
#: what :attr:`CoefReport.written` says of a coefficient the validation did not adopt
KEPT_VALIDATION = "kept prior (validation)"

HINTS: dict[str, str] = {
    "C_FT": "throttle steps in level flight at several airspeeds (separates thrust from drag)",
    "C_Fx": "level flight at several airspeeds, climbs and descents (alpha range)",
    "beta": "figure-eights and rudder/aileron doublets (sideslip excitation)",
    "C_Fy": "figure-eights and rudder doublets (sideslip excitation)",
    "C_Fz": "level flight at several airspeeds and pull-ups (alpha range)",
    "_da": "aileron (differential elevon) doublets, orbits in both directions",
    "_de": "elevator (symmetric elevon) doublets, pull-ups",
    "_dr": "rudder doublets, figure-eights",
    "_wx": "roll doublets, orbit entries and exits",
    "_wy": "pitch doublets, pull-ups",
    "_wz": "orbits and figure-eights (sustained yaw rate)",
    "_alpha": "level flight at several airspeeds (alpha range)",
    "0": "long straight level segments in both directions (trim terms)",
    "1": "long straight level segments in both directions (trim terms)",
}


def manoeuvre_hint(name: str) -> str:
    """The manoeuvre that excites a coefficient (Laupre & Skaloud 2020 combinations)."""
    for key in ("C_FT", "beta", "_da", "_de", "_dr", "_wx", "_wy", "_wz", "_alpha"):
        if key in name:
            return HINTS[key]
    for key in ("C_Fx", "C_Fy", "C_Fz"):
        if name.startswith(key):
            return HINTS[key]
    return HINTS["0"]


@dataclass(frozen=True)
class CoefReport:
    """One coefficient: estimate, 1-sigma, a-priori value/sigma, relative sigma, determined."""

    name: str
    value: float
    sigma: float
    prior: float
    prior_sigma: float
    rel_sigma: float
    determined: bool
    reason: str = ""  #: why not determined (empty when determined)
    sign: int = 0  #: the config's sign constraint (-1, 0, +1)
    sign_violated: bool = False  #: the estimate is on the wrong side of ``sign``
    #: why a determined estimate is not written (``identify.validate``: the identified set did
    #: not navigate better than the priors); empty when it is
    rejected: str = ""

    @property
    def has_prior(self) -> bool:
        """The config gives an a-priori value (not a placeholder of a config without one)."""
        return bool(np.isfinite(self.prior))

    @property
    def written(self) -> str:
        """What the written section carries: ``identified``, ``kept prior`` (not determined),
        ``sign violated`` (the prior kept; without one, the kind's generic prior) or
        ``flight, not determined`` (no prior to keep), or :data:`KEPT_VALIDATION` (determined,
        but the identified set failed its validation: the prior, or the kind's generic one)."""
        if self.sign_violated:
            return "sign violated"
        if self.rejected:
            return KEPT_VALIDATION
        if self.determined:
            return "identified"
        return "kept prior" if self.has_prior else "flight, not determined"


def coefficient_reports(
    res: FitResult, cfg: PlatformConfig, rel_limit: float = 0.5
) -> list[CoefReport]:
    """Per-coefficient determination verdicts."""
    placeholders = set(cfg.extra.get("placeholder_coefficients", ()))
    prior = {c.name: c for c in cfg.coefficients if c.name not in placeholders}
    signs = {c.name: c.sign for c in cfg.coefficients}
    out = []
    sigmas = res.sigmas()
    turb = {
        n
        for angle, names in ANGLE_DEPENDENT.items()
        if angle in res.turbulent_angles
        for n in names
    }
    poor = {  # in turbulence a poorly explained equation is errors-in-variables limited
        n
        for g in res.groups.values()
        if res.turbulent_angles and g.explained < MIN_EXPLAINED
        for n in g.names
    }
    for name, value in res.values().items():
        if name.startswith("nuis:"):
            continue
        sigma = sigmas[name]
        p = prior.get(name)
        pv, ps = (p.value, p.sigma) if p is not None else (float("nan"), float("nan"))
        sign = signs.get(name, 0)
        violated = sign * value < 0
        has_prior = bool(np.isfinite(ps) and ps > 0)
        scale = max(abs(value), abs(pv) if has_prior else 0.0, ps if has_prior else 0.0, 1e-6)
        rel = sigma / scale
        reason = ""
        if violated:
            reason = f"sign violated: estimate {value:.4g}, config sign {sign:+d}"
        elif rel > rel_limit:
            reason = f"sigma {rel:.2f} of its magnitude"
        elif has_prior and sigma > 0.5 * ps:
            reason = "the flight did not halve the a-priori sigma"
        elif name in poor:
            reason = f"turbulence: its equation explains < {MIN_EXPLAINED:.0%} of the variance"
        elif name in turb:
            reason = "turbulence: the flight's angle excitation is mostly gust"
        out.append(CoefReport(name, value, sigma, pv, ps, rel, not reason, reason, sign, violated))
    return out


def text_report(res: FitResult, reps: list[CoefReport], label: str) -> str:
    """Human-readable fit and excitation report."""
    lines = [f"identification of {label}: {res.n_samples} samples"]
    lines.append("equation  rms          explained  cond      outliers  ar1-inflation")
    unit = {"force": "N", "Mx": "N m", "My": "N m", "Mz": "N m"}
    for g in res.groups.values():
        lines.append(
            f"{g.group:8s}  {g.rms:9.4g} {unit[g.group]:3s} {g.explained:9.5f}  {g.cond:8.3g}  "
            f"{100 * g.outlier_fraction:6.1f} %  {g.inflation:6.2f}"
        )
    for k, (w, s) in enumerate(zip(res.wind, res.wind_sigma, strict=True)):
        lines.append(
            f"wind segment {k} [{res.seg_edges[k]:.1f}, {res.seg_edges[k + 1]:.1f}] s: "
            f"N {w[0]:.2f}+-{s[0]:.2f}  E {w[1]:.2f}+-{s[1]:.2f}  D {w[2]:.2f}+-{s[2]:.2f} m/s"
        )
    lines.append(f"moment air data: {res.air_data}")
    if res.reliability is not None:
        rel = ", ".join(f"{k} {max(v, 0.0):.2f}" for k, v in res.reliability.items())
        lines.append(
            f"non-gust fraction of the inertial angles' variance: {rel}; mostly gust (below "
            f"{MIN_RELIABILITY:.1f} before holding, the force slopes are attenuated): "
            f"{', '.join(res.turbulent_angles) or 'none'}"
        )
    if res.slope_from_prior:
        lines.append(f"held at the a-priori value (turbulence): {', '.join(res.slope_from_prior)}")
    poor = [g.group for g in res.groups.values() if g.explained < 0.5]
    if poor:
        lines.append(
            f"WARNING: poor fit of {', '.join(poor)} (explained variance < 0.5): turbulence "
            "(fly calibration flights in calm air) or dynamics the VDM lacks; do not trust "
            "these equations' coefficients"
        )
    sig = res.sigmas()
    for name, v in res.values().items():
        if name.startswith("nuis:"):
            grp, term = name[5:].split(":")
            u_str = ("N" if grp[0] == "F" else "N m") if term == "one" else "-"
            lines.append(
                f"unmodelled {grp} {term} term: {v:.4g} +- {sig[name]:.2g} {u_str} "
                "(not in the VDM: nuisance)"
            )
    lines.append(
        "coefficient   value        sigma       prior        rel.sigma  sign  determined  written"
    )
    for r in reps:
        lines.append(
            f"{r.name:12s} {r.value: .5g}  {r.sigma:.3g}  {r.prior: .5g}  {r.rel_sigma:8.3f}  "
            f"{'+-'[r.sign < 0] if r.sign else ' '}     {'yes' if r.determined else 'NO ':10s}  "
            f"{r.written}"
        )
    kept = [r.name for r in reps if r.written in ("kept prior", "sign violated", KEPT_VALIDATION)]
    if kept:
        lines.append(
            f"written at the a-priori value and sigma ({len(kept)} of {len(reps)}): "
            + ", ".join(kept)
        )
    bad = [r for r in reps if not r.determined]
    if bad:
        lines.append("not determined by this flight; fly:")
        for r in bad:
            lines.append(f"  {r.name} ({r.reason}): {manoeuvre_hint(r.name)}")
    return "\n".join(lines)


def coefficients_yaml(
    reps: list[CoefReport], cfg: PlatformConfig, label: str, sigma_floor: float = 0.2
) -> str:
    """The ``coefficients:`` section in the platform config's format (value, sigma, sign, unit,
    description, source): it replaces the config's section as is (``load_platform_config``).

    A coefficient the flight did not determine, or whose estimate is on the wrong side of its
    ``sign``, is written with exactly the config's a-priori value and sigma ("kept prior",
    "sign violated" in ``source``), as ``docs/new-platform.md`` promises. (Until issue 14 the
    undetermined ones carried the fit's posterior with a 20 % sigma: ``C_Fz_alpha`` -0.5 +- 0.1
    against a prior of -5.6 +- 5.6. On the six navigation flights of the former slow test
    ``tests/identify/test_outage_navigation.py`` the a-priori values navigated 199 m
    mean outage RMS against 195 m with the posterior, within the flights' noise. The cost: a
    determined coefficient fitted together with correlated undetermined ones is written next to
    their priors, e.g. the thrust constant C_FT1 0.115 fitted with C_FT2 / C_FT3 at -0.073 /
    -0.165, written next to their a-priori -0.060 / -0.108.) Without an
    a-priori value (a config without ``coefficients``) an undetermined one carries the flight's
    estimate, marked ``NOT DETERMINED``. Each coefficient keeps the config's ``sign`` field.

    Identified sigmas are at least ``sigma_floor * |value|``: the VDM is structurally simpler
    than any airframe, so the navigation filter must keep room to adapt the coefficients to the
    flight condition (a filter started from the tight statistical sigmas navigated a 5-minute
    outage far worse: the former ``tests/identify/test_outage_navigation.py``; the check is now
    ``vdmnav outage-check``, ``identify/outage_check.py``)."""
    units = _prior_fields(cfg, "unit")
    descs = _prior_fields(cfg, "description")
    generic = _generic_priors(cfg) if any(not r.has_prior for r in reps) else {}
    table: dict[str, dict[str, object]] = {}
    for r in reps:
        est = f"estimate {r.value:.4g} +- {r.sigma:.3g}"
        value: float
        why = r.rejected or r.reason
        if r.written in ("kept prior", "sign violated", KEPT_VALIDATION) and r.has_prior:
            value, sigma = r.prior, r.prior_sigma
            src = f"a priori, {r.written} by vdmnav identify {label} ({why}; {est})"
        elif (r.sign_violated or r.rejected) and r.name in generic:  # the kind's generic prior
            value, sigma = generic[r.name].value, generic[r.name].sigma
            what = "sign violated" if r.sign_violated else KEPT_VALIDATION
            src = f"generic a priori of kind {cfg.kind}, {what} by vdmnav identify "
            src += f"{label} ({why}; {est})"
        else:
            value = float(f"{r.value:.6g}")
            sigma = float(f"{max(r.sigma, sigma_floor * abs(r.value), 1e-9):.4g}")
            src = f"vdmnav identify {label}"
            if not r.determined:
                src += f" (NOT DETERMINED: {r.reason})"
        entry: dict[str, object] = {"value": value, "sigma": sigma}
        if r.sign and r.sign * value >= 0:
            entry["sign"] = r.sign
        entry.update(
            unit=units.get(r.name) or "-", description=descs.get(r.name) or r.name, source=src
        )
        table[r.name] = entry
    return yaml.safe_dump(
        {"coefficients": table}, sort_keys=False, default_flow_style=None, width=200
    )


def _generic_priors(cfg: PlatformConfig) -> dict[str, CoefficientPrior]:
    """The kind's generic a-priori coefficients (``config.generic_coefficients``)."""
    try:
        return {c.name: c for c in generic_coefficients(cfg.kind)}
    except (ConfigError, KeyError):
        return {}


def _prior_fields(cfg: PlatformConfig, key: str) -> dict[str, str]:
    """Per-coefficient ``unit`` / ``description`` from the config's raw YAML (if readable),
    else from the kind's reference config (a config without ``coefficients``)."""
    out: dict[str, str] = {}
    for path in (CONFIG_DIR / f"{KIND_MODELS.get(cfg.kind, '')}.yaml", cfg.path):
        try:
            with open(path) as fh:
                raw = yaml.safe_load(fh)
            table = raw.get("coefficients") or {}
            out.update({str(k): str(v[key]) for k, v in table.items() if key in v})
        except (OSError, AttributeError, TypeError, yaml.YAMLError):
            continue
    return out
