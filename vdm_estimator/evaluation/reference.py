"""What ``vdmnav evaluate`` measures against: the flight's truth or, without one, its GNSS fixes.

Two kinds of reference (``ReferenceKind``):

- ``"truth"``: the log's ``reference/truth`` stream (the simulator's truth, or an external
  reference written by an importer): positions, velocities and the true wind, so the wind floor
  and the held-wind oracle (``evaluation/floor.py``) can be computed.
- ``"gnss"``: the flight's GNSS fixes, for real (imported or recorded) flights that carry no
  truth. All fixes, including those withheld from navigation inside the injected outages:
  ``reference/gnss/pos`` (every fix, outage or not, as the ingest service records them) if the
  log has it, else ``sensor/gnss/pos`` (an imported log: every fix; navigation withholds them
  itself). Outside the outages the reference is the GNSS solution the navigator also used; inside
  them it is the held-back fixes. Errors are taken at the fix times (the solution interpolated
  there) at the antenna, without a lever-arm correction (TP2: 0.34 m), vertical against the GNSS
  height; the position NEES adds the fix's own 1-sigma (``sigma_ned``) to the method's. There is
  no true velocity, wind or air data: no wind floor, no held-wind oracle, no velocity NEES.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from shared import keys
from shared.flightlog import FlightLog, FlightLogError, read_flight
from vdm_estimator.evaluation.trajectory import Trajectory

ReferenceKind = Literal["truth", "gnss"]
#: what ``--against`` accepts: a kind, or ``auto`` (truth if the log has it, else GNSS)
CHOICES = ("auto", "truth", "gnss")

#: rows (and columns) that only a truth reference gives, with the reason printed under the table
NEEDS_TRUTH: dict[str, str] = {
    "wind_floor": "need the simulator's truth (true wind and air data)",
    "wind_hold": "need the simulator's truth (true wind and air data)",
}
#: the velocity NEES column too (the GNSS reference carries no velocity)
NEES_VEL_REASON = "the true velocity is needed"


@dataclass(frozen=True)
class FlightReference:
    """The reference trajectory of one flight log and what it is."""

    kind: ReferenceKind
    stream: str  # the flight-log stream it comes from
    trajectory: Trajectory
    outages: tuple[tuple[float, float], ...]
    t0_ns: int

    @property
    def description(self) -> str:
        if self.kind == "truth":
            return f"truth (`{self.stream}`)"
        return (
            f"GNSS fixes (`{self.stream}`; no truth in the log; inside outages the held-back fixes)"
        )

    def as_dict(self) -> dict[str, str]:
        return {"kind": self.kind, "stream": self.stream, "description": self.description}


def reference_from_flight(path: str | Path, against: str = "auto") -> FlightReference:
    """The reference of a flight log: ``against`` = ``truth``, ``gnss`` or ``auto`` (truth when
    the log has a ``reference/truth`` stream, else its GNSS fixes)."""
    if against not in CHOICES:
        raise ValueError(f"reference kind {against!r}: expected one of {', '.join(CHOICES)}")
    log = read_flight(path)
    has_truth = log.count(keys.REFERENCE_TRUTH) > 0
    if against == "truth" or (against == "auto" and has_truth):
        if not has_truth:
            raise FlightLogError(f"{path}: no truth ({keys.REFERENCE_TRUTH}) stream in the log")
        return FlightReference("truth", keys.REFERENCE_TRUTH, _truth(log), *_span(log))
    stream = next((s for s in (keys.REFERENCE_GNSS_POS, keys.GNSS_POS) if log.count(s) > 0), None)
    if stream is None:
        raise FlightLogError(
            f"{path}: nothing to evaluate against: no {keys.REFERENCE_TRUTH}, "
            f"{keys.REFERENCE_GNSS_POS} or {keys.GNSS_POS} stream"
        )
    return FlightReference("gnss", stream, _gnss(log, stream), *_span(log))


def _span(log: FlightLog) -> tuple[tuple[tuple[float, float], ...], int]:
    return tuple(log.info.outages), log.info.t0_ns


def _unique(t: np.ndarray, ok: np.ndarray | None = None) -> np.ndarray:
    """Indices in time order with duplicate stamps (and rows not ``ok``) dropped."""
    order = np.argsort(t, kind="stable")
    if ok is not None:
        order = order[ok[order]]
    return order[np.concatenate([[True], np.diff(t[order]) > 0])] if len(order) else order


def _truth(log: FlightLog) -> Trajectory:
    a = log.arrays(keys.REFERENCE_TRUTH)
    t = np.asarray(a["t_ns"], dtype=np.int64)
    keep = _unique(t)
    ref = Trajectory(
        "reference",
        t[keep],
        np.asarray(a["lla"], dtype=float)[keep],
        np.asarray(a["v_n"], dtype=float)[keep],
        np.asarray(a["wind_n"], dtype=float)[keep],
    )
    return ref


def _gnss(log: FlightLog, stream: str) -> Trajectory:
    """The fixes of ``stream`` (time order, duplicate stamps and non-finite fixes dropped)."""
    a = log.arrays(stream)
    t = np.asarray(a["t_ns"], dtype=np.int64)
    lla = np.asarray(a["lla"], dtype=float)
    sig = np.asarray(a["sigma_ned"], dtype=float)
    ok = np.all(np.isfinite(lla), axis=1) & np.all(np.isfinite(sig), axis=1)
    keep = _unique(t, ok)
    if not len(keep):
        raise FlightLogError(f"{log.path}: {stream} has no finite GNSS fix")
    return Trajectory("reference", t[keep], lla[keep], sigma_pos=sig[keep])
