"""Choosing, per VDMNav stream, the PX4 topic and multi-instance with the most usable samples.

PX4 logs the same quantity under several topics (``sensor_gps`` and ``vehicle_gps_position``,
``airspeed`` and ``airspeed_validated``) and instances, at rates that differ by 20x between
logs. Each candidate is scored by its count of usable samples (a 3D fix with UTC time; a finite
non-negative airspeed; a finite baro height): the best wins, the others are reported as skipped
with their numbers. Topic keys are ``name`` for instance 0 and ``name:k`` for instance k.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vdm_estimator.importers.summary import ImportSummary

Table = dict[str, np.ndarray]
Topics = dict[str, Table]
GPS_NAMES = ("sensor_gps", "vehicle_gps_position")  # v1.14+, older
AIRSPEED_NAMES = ("airspeed_validated", "airspeed")
BARO_NAMES = ("vehicle_air_data",)


def instances(topics: Topics, name: str) -> list[str]:
    """Keys of every logged instance of topic ``name``."""
    return [k for k in topics if k == name or k.startswith(name + ":")]


def _gps_ok(tab: Table) -> np.ndarray:
    n = len(tab.get("timestamp", ()))
    fix = np.asarray(tab.get("fix_type", np.full(n, 3)))
    utc = np.asarray(tab.get("time_utc_usec", np.zeros(n)))
    return (fix >= 3) & (utc > 0)


def _airspeed_ok(tab: Table) -> np.ndarray:
    v = np.asarray(
        tab.get("true_airspeed_m_s", np.full(len(tab.get("timestamp", ())), np.nan)), float
    )
    return np.isfinite(v) & (v >= 0)


def _baro_ok(tab: Table) -> np.ndarray:
    v = np.asarray(tab.get("baro_alt_meter", np.full(len(tab.get("timestamp", ())), np.nan)), float)
    return np.isfinite(v)


def _rate(tab: Table, ok: np.ndarray) -> float:
    t = np.asarray(tab["timestamp"], np.int64)[ok]
    return (len(t) - 1) / ((t[-1] - t[0]) * 1e-6) if len(t) > 1 and t[-1] > t[0] else 0.0


def best(
    topics: Topics,
    names: tuple[str, ...],
    usable: Callable[[Table], np.ndarray],
    what: str,
    summary: ImportSummary,
) -> str | None:
    """Key of the instance with the most usable samples (ties: the earlier name); the others
    go to ``summary.skipped`` with their count and rate."""
    scored: list[tuple[int, float, str]] = []
    for name in names:
        for key in instances(topics, name):
            tab = topics[key]
            ok = usable(tab) if len(tab.get("timestamp", ())) else np.zeros(0, bool)
            scored.append((int(ok.sum()), _rate(tab, ok) if ok.any() else 0.0, key))
    if not scored:
        return None
    order = sorted(range(len(scored)), key=lambda i: (-scored[i][0], i))
    chosen = scored[order[0]]
    if chosen[0] == 0:
        for _n, _, key in scored:
            summary.skip(key, f"no usable {what} samples")
        return None
    for i in order[1:]:
        n, rate, key = scored[i]
        summary.skip(
            key,
            f"{n} usable {what} samples ({rate:.1f} Hz) against {chosen[0]} "
            f"({chosen[1]:.1f} Hz) in {chosen[2]}",
        )
    return chosen[2]


def choose_gps(topics: Topics, summary: ImportSummary) -> str | None:
    return best(topics, GPS_NAMES, _gps_ok, "3D-fix", summary)


def choose_airspeed(topics: Topics, summary: ImportSummary) -> str | None:
    return best(topics, AIRSPEED_NAMES, _airspeed_ok, "airspeed", summary)


def choose_baro(topics: Topics, summary: ImportSummary) -> str | None:
    return best(topics, BARO_NAMES, _baro_ok, "baro", summary)
