"""Baselines of the evaluation, runnable from a time-ordered sequence of sensor events.

(a) Inertial coasting ("INS" column): the 15-state INS/GNSS EKF with GNSS suppressed during the
outages, so the INS runs alone from the last filtered state.
(b) Wind-relative dead reckoning: the EKF augmented with wind NED (18 states) fusing pitot TAS
(body x) and a synthetic zero-sideslip observation; during an outage airspeed + held wind bound
the velocity error (as PX4 EKF2 / ArduPilot EKF3 do on fixed wings).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from vdm_estimator.giinav.config import GiiNavConfig
from vdm_estimator.giinav.navigator import GiiNav
from vdm_estimator.outages import in_outage

__all__ = [
    "KINDS", "RunResult", "SensorEvent", "in_outage", "ins_coasting", "run_events",
    "wind_dead_reckoning",
]  # fmt: skip

Arr = npt.NDArray[np.float64]
KINDS = ("imu", "gnss_pos", "gnss_vel", "airspeed")


@dataclass(frozen=True)
class SensorEvent:
    """One sample. ``kind`` in :data:`KINDS`; ``a``/``b`` its payload:
    imu: (f_b, omega_b); gnss_pos: (lla, sigma_ned); gnss_vel: (v_n, sigma); airspeed: (tas,)."""

    t_ns: int
    kind: str
    a: Arr
    b: Arr | None = None


@dataclass
class RunResult:
    """Solutions recorded after IMU samples: t_ns (K,), lla (K,3), v_n (K,3), q_nb (K,4),
    pos_sigma (K,3) [m]; ``aligned`` (K,) bool."""

    t_ns: npt.NDArray[np.int64]
    lla: Arr
    v_n: Arr
    q_nb: Arr
    pos_sigma: Arr
    aligned: npt.NDArray[np.bool_]


def run_events(
    nav: GiiNav,
    events: Iterable[SensorEvent],
    outages: Sequence[tuple[int, int]] = (),
    record_every: int = 10,
    batch: bool = True,
) -> RunResult:
    """Feed events in order, suppressing GNSS in ``outages``; record every ``record_every``-th
    IMU sample. ``batch`` groups consecutive IMU samples (same result, faster offline)."""
    ts: list[int] = []
    rows: list[Arr] = []
    al: list[bool] = []
    n_imu = 0
    pend_t: list[int] = []
    pend_f: list[Arr] = []
    pend_w: list[Arr] = []

    def record() -> None:
        s = nav.solution()
        sd = np.sqrt(np.clip(np.diag(s.covariance)[0:3], 0.0, np.inf))
        rows.append(np.concatenate([s.lla, s.v_n, s.q_nb, sd]))
        ts.append(s.t_ns)
        al.append(s.aligned)

    def flush() -> None:
        if pend_t:
            nav.process_imu_batch(
                np.array(pend_t, dtype=np.int64), np.array(pend_f), np.array(pend_w)
            )
            pend_t.clear()
            pend_f.clear()
            pend_w.clear()

    for ev in events:
        if ev.kind == "imu":
            assert ev.b is not None
            n_imu += 1
            if batch:
                pend_t.append(ev.t_ns)
                pend_f.append(ev.a)
                pend_w.append(ev.b)
                if n_imu % record_every == 0:
                    flush()
                    record()
            else:
                nav.process_imu(ev.t_ns, ev.a, ev.b)
                if n_imu % record_every == 0:
                    record()
            continue
        flush()
        if ev.kind in ("gnss_pos", "gnss_vel"):
            nav.set_gnss_enabled(not in_outage(ev.t_ns, outages))
            if ev.kind == "gnss_pos":
                assert ev.b is not None
                nav.process_gnss_pos(ev.t_ns, ev.a, ev.b)
            else:
                nav.process_gnss_vel(ev.t_ns, ev.a, ev.b if ev.b is not None else 0.1)
        elif ev.kind == "airspeed":
            nav.process_airspeed(ev.t_ns, float(ev.a[0]))
        else:
            raise ValueError(f"run_events: unknown event kind {ev.kind!r} at t_ns={ev.t_ns}")
    flush()
    arr = np.array(rows) if rows else np.zeros((0, 13))
    return RunResult(
        np.array(ts, dtype=np.int64),
        arr[:, 0:3],
        arr[:, 3:6],
        arr[:, 6:10],
        arr[:, 10:13],
        np.array(al, dtype=bool),
    )


def ins_coasting(config: GiiNavConfig | None = None) -> GiiNav:
    """Baseline (a): the 15-state INS/GNSS navigator (coasts when GNSS is suppressed)."""
    cfg = config or GiiNavConfig()
    return GiiNav(dataclasses.replace(cfg, wind_states=False))


def wind_dead_reckoning(config: GiiNavConfig | None = None) -> GiiNav:
    """Baseline (b): navigator with wind states fusing airspeed and zero sideslip."""
    cfg = config or GiiNavConfig()
    return GiiNav(dataclasses.replace(cfg, wind_states=True))
