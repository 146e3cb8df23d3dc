"""Predictive validation of identified coefficients: adopted only if they navigate better.

Issue 14 sec. 3 asks that ``vdmnav identify`` never make navigation worse than the a-priori
values it started from. A regression fit can improve the equations' residuals and still hurt
the navigator (a thrust constant biased by the command map, a coefficient correlated with others
kept at their priors), so, as flight-test system identification validates an identified model on
flight data by what it predicts (Klein and Morelli 2006, ch. 11), ``identify`` checks the set it
would write by the use it is for:

1. **Validation outages** (:func:`validation_passes`, :data:`LAYOUT`): inside the
   identification window, after a lead of 120 s for the hand-over from GiiNav and the filter's
   convergence, as many outages of 120 s as fit, 60 s of GNSS between them; and a second pass
   with them all 90 s later (half their period), so that the outages cover the window evenly
   (a 10-minute window: 135, 315 s and 225, 405 s after its start at 15 s).
2. **Navigation**: per pass, the VDM filter (``vdm``, the configured filter) over the flight up
   to the pass's last outage, GNSS withheld in its outages, once with the config as it is (the
   priors) and once with the identified ``coefficients:`` section in its place.
3. **Score**: horizontal RMS over each validation outage against the withheld GNSS fixes
   (``vdmnav evaluate``'s GNSS reference: a real user's log has no truth; both runs carry the
   same antenna lever arm, so it cancels in the comparison).
4. **Decision**: the identified set is adopted when it navigates every validation outage no
   worse than the priors and their mean better (a dominance test: the promise is "never worse",
   so a set that loses one outage to win another is not taken); otherwise every identified
   coefficient is written at its prior (value and sigma; the kind's generic prior for a config
   without ``coefficients``), marked ``kept prior (validation)`` with both scores in its
   ``source``. The dominance rule and the second pass were chosen after the first pass and both
   rules were seen on the six calibration flights of ``vdmnav outage-check`` (``docs/results.md``
   round 13): with one pass, "better on the mean" and dominance differ on one of them, and the
   second pass refuses one set that one pass adopted and later navigated 11 % worse.

The validation outages lie inside the data the coefficients were fitted on: what they test is not
the fit (whose residuals are the regression's) but whether the set predicts the aircraft's path
better than the priors with the filter's own coefficient learning running: the question the user
asks. A window too short for one validation outage after the lead is not validated (said so).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import yaml

from shared.flightlog import FlightLog, FlightLogError, read_flight
from shared.messages import Message
from vdm_estimator.config import (
    ConfigError,
    PlatformConfig,
    load_platform_config,
    parse_platform_config,
    resolve_config_path,
)
from vdm_estimator.evaluation.reference import FlightReference, reference_from_flight
from vdm_estimator.identify.preprocess import IdentificationError
from vdm_estimator.identify.report import CoefReport

METHOD = "vdm"  #: the navigation method validated (the configured VDM filter)

Span = tuple[float, float]  # (start [s], duration [s]) after the flight's start


@dataclass(frozen=True)
class Layout:
    """Where the validation outages go in a window (seconds)."""

    lead_s: float = 120.0  #: from the window's start to the first outage
    outage_s: float = 120.0  #: length of one outage
    gap_s: float = 60.0  #: GNSS between two outages
    passes: int = 2  #: navigation passes, each pass's outages shifted by period / passes


LAYOUT = Layout()  #: the default (a 10-minute window: two passes of two outages)


@dataclass(frozen=True)
class Validation:
    """Outcome: the outages, per-outage horizontal RMS [m] with the priors and with the
    identified set, and whether the identified set is adopted (``None``: not validated, with
    ``note`` saying why)."""

    spans: tuple[Span, ...]
    prior_rms: tuple[float, ...] = ()
    identified_rms: tuple[float, ...] = ()
    adopted: bool | None = None
    note: str = ""

    @property
    def prior_mean(self) -> float:
        return float(np.mean(self.prior_rms)) if self.prior_rms else math.nan

    @property
    def identified_mean(self) -> float:
        return float(np.mean(self.identified_rms)) if self.identified_rms else math.nan

    def summary(self) -> str:
        """One line for the report."""
        if self.adopted is None:
            return f"validation: not run ({self.note})"
        outs = ", ".join(f"{s:.0f}+{d:.0f} s" for s, d in self.spans)
        cells = "; ".join(
            f"{s:.0f} s: {i:.1f} vs {p:.1f} m"
            for (s, _), i, p in zip(self.spans, self.identified_rms, self.prior_rms, strict=True)
        )
        verdict = "identified coefficients adopted" if self.adopted else (
            "identified coefficients NOT adopted (worse than the priors on an outage, or no "
            "better on their mean): written at their priors"
        )  # fmt: skip
        return (
            f"validation ({METHOD}, GNSS withheld {outs}, horizontal RMS against the withheld "
            f"fixes, identified vs prior): {cells}; mean {self.identified_mean:.1f} vs "
            f"{self.prior_mean:.1f} m: {verdict}"
        )

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Validation:
        """The inverse of :meth:`as_dict`."""
        return cls(
            tuple((float(a), float(b)) for a, b in d["spans_s"]),
            tuple(float(x) for x in d["prior_rms_m"]),
            tuple(float(x) for x in d["identified_rms_m"]),
            d["adopted"],
            str(d.get("note", "")),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "spans_s": [list(s) for s in self.spans],
            "prior_rms_m": list(self.prior_rms),
            "identified_rms_m": list(self.identified_rms),
            "adopted": self.adopted,
            "note": self.note,
        }


def validation_passes(
    window: tuple[float, float], layout: Layout = LAYOUT
) -> tuple[tuple[Span, ...], ...]:
    """The validation outages of an identification window ``(start, end)`` [s], per navigation
    pass (passes without an outage that fits are left out)."""
    lo, hi = window
    period = layout.outage_s + layout.gap_s
    passes = []
    for k in range(max(1, layout.passes)):
        out: list[Span] = []
        t = lo + layout.lead_s + k * period / max(1, layout.passes)
        while t + layout.outage_s <= hi:
            out.append((t, layout.outage_s))
            t += period
        if out:
            passes.append(tuple(out))
    return tuple(passes)


def adopts(identified: tuple[float, ...], prior: tuple[float, ...]) -> bool:
    """The decision: no worse on every outage and better on the mean (ties: the priors)."""
    ok = all(i <= p for i, p in zip(identified, prior, strict=True))
    return bool(ok and np.mean(identified) < np.mean(prior))


class _Until:
    """A read-only view of a flight log whose messages stop at ``end_ns`` (arrival time): the
    navigation runs only as far as the validation needs."""

    def __init__(self, log: FlightLog, end_ns: int) -> None:
        self._log, self._end = log, end_ns
        self.info = log.info

    def messages(self, suffixes: Any = None) -> Iterator[tuple[str, int, Message]]:
        for suffix, t, msg in self._log.messages(suffixes):
            if t > self._end:
                return
            yield suffix, t, msg

    def __getattr__(self, name: str) -> Any:
        return getattr(self._log, name)


def with_section(path: Path, section_yaml: str) -> dict[str, Any]:
    """The parsed YAML of the config at ``path`` with its ``coefficients:`` section replaced by
    (or, for a config without one, set to) ``section_yaml``'s."""
    try:
        raw = yaml.safe_load(path.read_text())
        raw["coefficients"] = yaml.safe_load(section_yaml)["coefficients"]
    except (OSError, TypeError, KeyError, yaml.YAMLError) as exc:
        raise IdentificationError(f"{path}: cannot build the identified config: {exc}") from exc
    return cast(dict[str, Any], raw)


def replaced_coefficients(path: Path, section_yaml: str) -> PlatformConfig:
    """The config at ``path`` with ``section_yaml``'s coefficients (:func:`with_section`)."""
    try:
        return parse_platform_config(with_section(path, section_yaml), str(path))
    except ConfigError as exc:
        raise IdentificationError(f"{path}: cannot build the identified config: {exc}") from exc


def outage_rms(
    log: FlightLog, cfg: PlatformConfig, spans: tuple[Span, ...], ref: FlightReference
) -> tuple[float, ...]:
    """Horizontal RMS [m] of the configured VDM over each of ``spans`` (GNSS withheld there),
    against the withheld GNSS fixes (``ref``, the flight's GNSS reference); the flight navigated
    up to the last span's end."""
    from vdm_estimator.evaluation.cli_helpers import solution_trajectories
    from vdm_estimator.evaluation.report import evaluate
    from vdm_estimator.navigate_methods import navigate_methods

    end_ns = log.info.t0_ns + int(round((spans[-1][0] + spans[-1][1] + 1.0) * 1e9))
    sol = navigate_methods(cast(FlightLog, _Until(log, end_ns)), cfg, spans, [METHOD])
    traj = solution_trajectories(sol)
    if METHOD not in traj:
        return tuple(math.inf for _ in spans)  # no solution: never better than anything
    res = evaluate(str(log.path), ref.trajectory, {METHOD: traj[METHOD]}, spans, ref.t0_ns,
                   ref.as_dict())  # fmt: skip
    out = []
    for o in res["outages"]:
        m = o["methods"].get(METHOD, {})
        rms = float(m.get("rms_h_m", math.inf))
        out.append(rms if math.isfinite(rms) and not m.get("diverged") else math.inf)
    return tuple(out)


def validate(
    flight: str | Path,
    config: str | Path,
    section_yaml: str,
    window: tuple[float, float],
    layout: Layout = LAYOUT,
) -> Validation:
    """Navigate the validation outages of ``window`` with the platform config ``config`` as the
    navigator loads it (the priors; the kind's generic ones for a config without
    ``coefficients``) and with the identified ``section_yaml`` in its place; the identified set
    is adopted when it is no worse on each and better on their mean (:func:`adopts`)."""
    passes = validation_passes(window, layout)
    if not passes:
        need = layout.lead_s + layout.outage_s
        span = window[1] - window[0]
        return Validation((), note=f"the window is {span:.0f} s, under {need:.0f} s")
    path = resolve_config_path(config)
    try:
        cfg = load_platform_config(path)
    except ConfigError as exc:
        raise IdentificationError(str(exc)) from exc
    ident = replaced_coefficients(path, section_yaml)
    flat = tuple(s for spans in passes for s in spans)
    try:
        log = read_flight(flight)
        ref = reference_from_flight(log.path, "gnss")  # once, for all four runs
        prior = tuple(r for spans in passes for r in outage_rms(log, cfg, spans, ref))
        found = tuple(r for spans in passes for r in outage_rms(log, ident, spans, ref))
    except (FlightLogError, ValueError) as exc:  # e.g. no GNSS fix inside an outage
        return Validation(flat, note=f"cannot score the outages: {exc}")
    return Validation(flat, prior, found, adopts(found, prior))


def apply(reps: list[CoefReport], v: Validation) -> list[CoefReport]:
    """The reports with every identified coefficient marked ``rejected`` when ``v`` did not
    adopt the identified set (unchanged otherwise)."""
    if v.adopted is not False:
        return reps
    why = (
        f"validation: navigated {v.identified_mean:.1f} m against {v.prior_mean:.1f} m with the "
        f"priors over {len(v.spans)} outage(s)"
    )
    return [dataclasses.replace(r, rejected=why) if r.written == "identified" else r for r in reps]
