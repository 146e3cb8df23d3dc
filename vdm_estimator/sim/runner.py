"""Run a scenario: truth model, trim, wind, autopilot clock, compiled loop -> :class:`SimRun`.

Sensor messages are produced from the run by :mod:`vdm_estimator.sim.output`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from shared.progress import ProgressFactory
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim import options as opt
from vdm_estimator.sim.autopilot import NS_AP, S_HCMD
from vdm_estimator.sim.clocks import ApClock, make_clock, tick_steps
from vdm_estimator.sim.config import TruthModel, load_imu, load_sensors, load_truth, perturb
from vdm_estimator.sim.integrate import run_loop, run_span
from vdm_estimator.sim.missions import as_array
from vdm_estimator.sim.scenarios import Scenario, get_scenario, home_lla
from vdm_estimator.sim.trim import Trim, trim
from vdm_estimator.sim.wind import wind_series, with_overrides

Arr = np.ndarray
SIM_RATE_HZ = 500


class SimulationError(RuntimeError):
    """The simulated aircraft left the flight envelope (crash or numerical failure)."""


@dataclass(frozen=True)
class SimSettings:
    """Run settings: seed, optional duration [s], IMU model/rate, integration rate [Hz],
    coefficient error fraction ``perturbation`` (None: the truth YAML's), and the sensitivity
    options (None: the scenario's / sensors.yaml's): mean wind speed [m/s], wind direction
    (blowing from, [deg]), turbulence level, GNSS latency (mean [s], max [s] or None)."""

    seed: int = 0
    duration_s: float | None = None
    imu: str | None = None
    imu_rate_hz: int | None = None
    sim_rate_hz: int = SIM_RATE_HZ
    perturbation: float | None = None
    wind_speed: float | None = None
    wind_dir_deg: float | None = None
    turbulence: str | None = None
    gnss_latency_s: tuple[float, float | None] | None = None

    def __post_init__(self) -> None:
        if self.perturbation is not None:
            opt.check_coef_error(self.perturbation, "SimSettings.perturbation")
        if self.wind_speed is not None:
            opt.check_wind_speed(self.wind_speed, "SimSettings.wind_speed")
        if self.wind_dir_deg is not None:
            opt.check_wind_dir(self.wind_dir_deg, "SimSettings.wind_dir_deg")
        if self.turbulence is not None:
            opt.check_turbulence(self.turbulence, "SimSettings.turbulence")
        if self.gnss_latency_s is not None:
            opt.check_latency(*self.gnss_latency_s, where="SimSettings.gnss_latency_s")

    def as_dict(self) -> dict[str, object]:
        """The settings as JSON-ready values (for ``FlightInfo.extra``)."""
        d: dict[str, object] = dict(self.__dict__)
        if self.gnss_latency_s is not None:
            d["gnss_latency_s"] = list(self.gnss_latency_s)
        return d


def sensors_with_latency(sens: dict[str, Any], st: SimSettings) -> dict[str, Any]:
    """``sensors.yaml`` settings with ``st.gnss_latency_s`` applied to the GNSS group."""
    if st.gnss_latency_s is None:
        return sens
    mean_s, max_s = st.gnss_latency_s
    gnss = dict(sens["gnss"])
    gnss["latency_mean_s"] = mean_s
    gnss["latency_max_s"] = 2.0 * mean_s if max_s is None else max_s
    return {**sens, "gnss": gnss}


@dataclass(frozen=True)
class SimRun:
    """A finished truth run. ``store``: rows (N, NST) at the IMU rate; ``cmds``: autopilot ticks
    (M, 6) = [step, t, u0..u3]; ``dt_store`` [s]."""

    scenario: Scenario
    settings: SimSettings
    model: TruthModel
    trim: Trim
    clock: ApClock
    store: np.ndarray
    cmds: np.ndarray
    dt: float
    dt_store: float
    imu_cfg: dict[str, object]
    sensors_cfg: dict[str, object]
    h0: float
    duration_s: float


def autopilot_array(model: TruthModel, tr: Trim, lla0: np.ndarray, loop_leg: int) -> np.ndarray:
    """The ``AP`` settings array of :mod:`vdm_estimator.sim.layout`."""
    AP = np.zeros(L.NAP)
    for k, v in model.gains.items():
        if k not in L.AP_INDEX:
            raise ValueError(f"{model.source}.autopilot: unknown gain {k!r}")
        AP[L.AP_INDEX[k]] = v
    AP[L.A_LAT0], AP[L.A_LON0], AP[L.A_H0] = lla0
    AP[L.A_THR_TRIM] = tr.u[0]
    if model.kind == "delta":
        AP[L.A_E_TRIM] = 0.5 * (tr.u[1] + tr.u[2])
        AP[L.A_A_TRIM] = 0.5 * (tr.u[1] - tr.u[2])
    else:
        AP[L.A_A_TRIM], AP[L.A_E_TRIM], AP[L.A_R_TRIM] = tr.u[1], tr.u[2], tr.u[3]
    AP[L.A_THETA_TRIM] = tr.theta
    AP[L.A_LOOP_LEG] = loop_leg
    return AP


def _rngs(seed: int, n: int) -> list[np.random.Generator]:
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]


@dataclass(frozen=True)
class Flight:
    """A set-up flight (everything a run needs before its loop)."""

    scenario: Scenario
    settings: SimSettings
    model: TruthModel
    trim: Trim
    clock: ApClock
    imu_cfg: dict[str, Any]
    sensors_cfg: dict[str, Any]
    wind: Arr  # (n_steps + 1, 3) [m/s]
    tick: Arr  # (n_steps + 1,) bool
    AP: Arr
    legs: Arr
    h0: float
    ground: float
    dt: float  # integration step [s]
    store_every: int  # integration steps per stored row (IMU sample)
    n_steps: int
    duration_s: float

    @property
    def n_rows(self) -> int:
        """Stored truth rows of the whole flight (row 0 at t = 0)."""
        return self.n_steps // self.store_every + 1

    @property
    def dt_store(self) -> float:
        """IMU sample period [s]."""
        return self.store_every * self.dt

    def step_of(self, rate_hz: float) -> int:
        """Rows between two samples of a stream at ``rate_hz`` (as ``output._every``)."""
        return int(round(1.0 / (rate_hz * self.dt_store)))


def step_rates(st: SimSettings, imu_cfg: dict[str, Any], sens: dict[str, Any]) -> tuple[int, int]:
    """(IMU rate, integration rate) [Hz] of a flight: the integration rate is the smallest
    multiple of the IMU rate at or above ``st.sim_rate_hz``; ``ValueError`` for rates that do
    not fit the sensors' (each must divide the IMU rate)."""
    imu_rate = int(st.imu_rate_hz or imu_cfg["rate_hz"])
    if not 100 <= imu_rate <= 2000 or 10**9 % imu_rate:
        raise ValueError(f"simulate: IMU rate {imu_rate} Hz must be in [100, 2000] and divide 1e9")
    for grp in ("gnss", "baro", "airspeed", "rpm", "reference"):
        r = float(sens[grp]["rate_hz"])
        if imu_rate % r:
            raise ValueError(f"sensors.yaml: {grp}.rate_hz {r} must divide the IMU rate {imu_rate}")
    return imu_rate, imu_rate * max(1, math.ceil(st.sim_rate_hz / imu_rate))


def prepare(name: str, settings: SimSettings | None = None) -> Flight:
    """Set up scenario ``name`` for a run (:func:`simulate` in one loop, or
    :class:`~vdm_estimator.sim.live.LiveSim` chunk by chunk): checks, wind, trim, mission,
    autopilot settings and clock; ``KeyError`` for an unknown scenario, ``ValueError`` for bad
    settings."""
    st = settings or SimSettings()
    sc0 = get_scenario(name)
    sc = replace(sc0, wind=with_overrides(sc0.wind, st.wind_speed, st.wind_dir_deg, st.turbulence))
    duration = sc.duration_s if st.duration_s is None else float(st.duration_s)
    if not duration > 0.0:
        raise ValueError(f"simulate: duration must be > 0 s, got {duration}")
    model = perturb(load_truth(sc.platform), st.perturbation)
    imu_cfg = load_imu(st.imu or sc.imu)
    sens = sensors_with_latency(load_sensors(), st)
    imu_rate, sim_rate = step_rates(st, imu_cfg, sens)
    dt = 1.0 / sim_rate
    n_steps = int(round(duration * sim_rate))
    r_wind, r_clock = _rngs(st.seed, 2)
    wind = wind_series(sc.wind, n_steps + 1, dt, model.airspeed, r_wind)
    lat0, lon0, ground = home_lla()
    h0 = ground + model.height_agl
    lla0 = np.array([lat0, lon0, h0])
    tr = trim(model, model.airspeed, lla0, sc.heading0, wind[0])
    legs = as_array(sc.mission(h0, model.airspeed, sc.scale))
    AP = autopilot_array(model, tr, lla0, loop_leg=1 if len(legs) > 1 else 0)
    clock = make_clock(sens["autopilot_clock"], r_clock)
    tick = tick_steps(clock, n_steps, dt)
    return Flight(sc, st, model, tr, clock, imu_cfg, sens, wind, tick, AP, legs, h0, ground, dt,
                  sim_rate // imu_rate, n_steps, duration)  # fmt: skip


#: flight time flown per compiled call when progress is reported [s]
PROGRESS_SPAN_S = 5.0


def simulate(
    name: str, settings: SimSettings | None = None, progress: ProgressFactory | None = None
) -> SimRun:
    """Fly scenario ``name``; deterministic in ``settings.seed``. Raises
    :class:`SimulationError` if the aircraft crashes, ``KeyError`` for an unknown scenario.
    ``progress``: the flight is flown in spans of :data:`PROGRESS_SPAN_S` (the same result) and
    each span's end reported to the progress it makes."""
    f = prepare(name, settings)
    s_ap = np.zeros(NS_AP)
    s_ap[S_HCMD] = f.h0
    if progress is None:
        store, cmds, _, status = run_loop(
            f.trim.x, f.trim.u, f.model.P, f.AP, f.legs, s_ap, f.wind, f.tick, f.dt,
            1.0 / f.clock.rate_hz, f.store_every, f.ground + 5.0,
        )  # fmt: skip
    else:
        with progress(f"simulate {name}", f.duration_s) as bar:
            store, cmds, status = _fly_in_spans(f, s_ap, bar.update)
    if status != 0:
        t_fail = store[-1, L.ST_T]
        what = "hit the ground" if status == 1 else "diverged numerically"
        raise SimulationError(
            f"scenario {name!r} seed {f.settings.seed}: aircraft {what} at t={t_fail:.1f} s"
        )
    return SimRun(f.scenario, f.settings, f.model, f.trim, f.clock, store, cmds, f.dt,
                  f.dt_store, f.imu_cfg, f.sensors_cfg, f.h0, f.duration_s)  # fmt: skip


def _fly_in_spans(f: Flight, s_ap: Arr, report: Callable[[float], None]) -> tuple[Arr, Arr, int]:
    """:func:`run_loop`'s flight as consecutive :func:`run_span` calls; ``report(t_s)`` after
    each. Returns (store rows, command rows, status)."""
    x, u = f.trim.x.copy(), f.trim.u.copy()
    n = len(f.tick)
    span = max(f.store_every, int(round(PROGRESS_SPAN_S / f.dt)) // f.store_every * f.store_every)
    stores: list[Arr] = []
    cmds: list[Arr] = []
    status = 0
    dt_ap = 1.0 / f.clock.rate_hz
    for k0 in range(0, n, span):
        k1 = min(k0 + span, n)
        st, cm, status = run_span(x, u, f.model.P, f.AP, f.legs, s_ap, f.wind, f.tick, f.dt,
                                  dt_ap, f.store_every, f.ground + 5.0, k0, k1)  # fmt: skip
        stores.append(st)
        cmds.append(cm)
        report(min(k1, n - 1) * f.dt)
        if status != 0:
            break
    return np.concatenate(stores), np.concatenate(cmds), status


def summary(run: SimRun) -> dict[str, float]:
    """A few numbers describing the flown trajectory (for logs and tests)."""
    s = run.store
    h = s[:, L.ST_X + 2]
    V = s[:, L.ST_VA]
    return {
        "duration_s": float(s[-1, L.ST_T]),
        "h_min": float(h.min() - run.h0),
        "h_max": float(h.max() - run.h0),
        "V_min": float(V.min()),
        "V_max": float(V.max()),
        "alpha_max_deg": math.degrees(float(np.max(np.abs(s[:, L.ST_VA + 1])))),
    }
