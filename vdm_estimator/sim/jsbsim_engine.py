"""JSBSim as a second flight engine: our scenarios, autopilot, wind and sensors on its physics.

:func:`simulate_jsbsim` sets a flight up as :func:`vdm_estimator.sim.runner.prepare` does (same
scenario, wind series, autopilot clock and mission, distances scaled by the aircraft's
``mission_scale``), loads the JSBSim model, checks the control signs
(:mod:`~vdm_estimator.sim.jsbsim_controls`), trims it (:mod:`~vdm_estimator.sim.jsbsim_trim`),
flies a settle phase under our autopilot on a straight line ending at home, then records. Each
step of ``dt``: JSBSim runs with rectangular Euler integrators and our wind written into its
atmosphere; the specific force and angular rate of every step are summed into the same running
integrals as our engine's, so the IMU samples are exact averages of the increments JSBSim
integrated. The result is a :class:`~vdm_estimator.sim.runner.SimRun` (truth rows in the
``ST_*`` layout), so :mod:`vdm_estimator.sim.output` writes the same flight log.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from shared.flightlog import FlightInfo
from shared.progress import ProgressFactory, silent
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim import missions as ms
from vdm_estimator.sim.autopilot import (
    NS_AP,
    S_GAM,
    S_HCMD,
    S_INIT,
    S_LEG,
    S_LEG_T0,
    S_SWEPT,
    autopilot_step,
)
from vdm_estimator.sim.clocks import make_clock, tick_steps
from vdm_estimator.sim.config import TruthModel, load_imu, load_sensors
from vdm_estimator.sim.jsbsim_config import JsbsimAircraft, load_jsbsim_aircraft
from vdm_estimator.sim.jsbsim_controls import Controls, detect_signs
from vdm_estimator.sim.jsbsim_frames import (
    FT,
    Reader,
    check_model,
    open_fdm,
    quat_from_euler_many,
)
from vdm_estimator.sim.jsbsim_trim import JsbsimTrim, set_state, trim
from vdm_estimator.sim.missions import as_array
from vdm_estimator.sim.output import gnss_latency_summary, imu_error_summary, t0_ns
from vdm_estimator.sim.runner import (
    SimRun,
    SimSettings,
    SimulationError,
    _rngs,
    autopilot_array,
    sensors_with_latency,
    step_rates,
)
from vdm_estimator.sim.scenarios import Scenario, get_scenario, home_lla
from vdm_estimator.sim.trim import Trim
from vdm_estimator.sim.wind import direction_from_deg, wind_series, with_overrides

Arr = np.ndarray
FLOOR_AGL = 5.0  # [m] below this height above ground the flight has crashed


@dataclass(frozen=True)
class JsbsimRun:
    """A finished JSBSim flight: the :class:`SimRun` :mod:`output` writes, plus what only a
    JSBSim flight has (model, aircraft folder, control signs, its own trim, set-up time)."""

    run: SimRun
    aircraft: JsbsimAircraft
    aircraft_dir: Path
    controls: Controls
    jsb_trim: JsbsimTrim
    version: str


def _model(ac: JsbsimAircraft, xml: Path) -> TruthModel:
    P = np.zeros(L.NP)
    P[L.DELTA_WING] = 1.0 if ac.kind == "delta" else 0.0
    P[L.RIX : L.RIZ + 1] = ac.r_bI
    return TruthModel(ac.platform_config, ac.kind, P, ac.r_bI, ac.r_bG, ac.r_bP, ac.airspeed,
                      ac.height_agl, dict(ac.gains), 0.0, 0, str(xml),
                      3 if ac.kind == "delta" else 4)  # fmt: skip


def _ned_to_lla(lla0: Arr, n: float, e: float, h: float) -> Arr:
    from shared.earth import radii

    M, N = radii(float(lla0[0]))
    return np.array([lla0[0] + n / (M + h), lla0[1] + e / ((N + h) * math.cos(lla0[0])), h])


def _x_of(row: Arr, omega: Arr) -> Arr:
    """Our state vector (NX,) from a :meth:`Reader.row` row and omega_ib^b (integrals zero)."""
    x = np.zeros(L.NX)
    x[0:3] = row[0:3]
    x[L.X_V : L.X_V + 3] = row[3:6]
    x[L.X_Q : L.X_Q + 4] = quat_from_euler_many(row[None, 6:9])[0]
    x[L.X_W : L.X_W + 3] = omega
    x[L.X_A] = row[12]
    x[L.X_A + 1 : L.X_A + 4] = row[13:16]
    return x


class _Flyer:
    """One FDM flown by our autopilot (state reads, ticks, wind writes)."""

    def __init__(self, fdm: Any, reader: Reader, controls: Controls, model: TruthModel,
                 AP: Arr, floor: float):  # fmt: skip
        self.fdm, self.reader, self.controls, self.model = fdm, reader, controls, model
        self.AP, self.floor = AP, floor
        self.raw = np.zeros(9)
        self.row = np.zeros(16)

    def read(self, full: bool) -> None:
        """Read the per-step values, and the whole row when ``full``."""
        self.reader.step(self.raw)
        if full:
            self.reader.row(self.row, self.controls.defl_sign)

    def tick(self, t: float, w_n: Arr, legs: Arr, s_ap: Arr, dt_ap: float, u: Arr) -> None:
        x = _x_of(self.row, self.raw[3:6])
        autopilot_step(x, t, w_n, self.model.P, self.AP, legs, s_ap, dt_ap, u)
        self.controls.apply(self.fdm, u)

    def check(self, t: float, what: str) -> None:
        h = self.row[2]
        if not math.isfinite(h) or h < self.floor:
            raise SimulationError(f"{what}: aircraft hit the ground at t={t:.1f} s (h={h:.1f} m)")


def _settle(fl: _Flyer, ac: JsbsimAircraft, lla0: Arr, psi: float, w0: Arr, u: Arr,
            s_ap: Arr, dt: float, rate_hz: float) -> None:  # fmt: skip
    """Fly ``ac.settle_s`` on the line through home along ``psi`` in the steady wind ``w0``."""
    n = int(round(ac.settle_s / dt))
    d = ac.airspeed * ac.settle_s
    c, s = math.cos(psi), math.sin(psi)
    legs = as_array([ms.line(-d * c, -d * s, 1e5 * c, 1e5 * s, float(lla0[2]), ac.airspeed)])
    every = max(1, int(round(1.0 / (rate_hz * dt))))
    fl.reader.set_wind(w0)
    for k in range(n):
        fl.read(k % every == 0)
        if k % every == 0:
            fl.tick(k * dt, w0, legs, s_ap, every * dt, u)
            fl.check(k * dt - ac.settle_s, f"{ac.model} settle phase")
        fl.fdm.run()
    for i in (S_LEG, S_LEG_T0, S_GAM, S_SWEPT, S_INIT):
        s_ap[i] = 0.0


def _store(steps: Arr, rows: Arr, urows: Arr, wind: Arr, se: int, dt: float, r_bI: Arr) -> Arr:
    """Truth rows (N, NST) from per-step reads ``steps`` (n+1, 9) and per-row reads ``rows``."""
    f_b, w, wd = steps[:, 0:3], steps[:, 3:6], steps[:, 6:9]
    f_I = f_b + np.cross(wd, r_bI) + np.cross(w, np.cross(w, r_bI))
    SF = np.vstack([np.zeros(3), np.cumsum(f_I[:-1] * dt, axis=0)])
    SW = np.vstack([np.zeros(3), np.cumsum(w[:-1] * dt, axis=0)])
    idx = np.arange(len(rows)) * se
    st = np.zeros((len(rows), L.NST))
    st[:, L.ST_T] = idx * dt
    x = st[:, L.ST_X : L.ST_X + L.NX]
    x[:, 0:6] = rows[:, 0:6]
    x[:, L.X_Q : L.X_Q + 4] = quat_from_euler_many(rows[:, 6:9])
    x[:, L.X_W : L.X_W + 3] = w[idx]
    x[:, L.X_A] = rows[:, 12]
    x[:, L.X_A + 1 : L.X_A + 4] = rows[:, 13:16]
    x[:, L.X_SF : L.X_SF + 3] = SF[idx]
    x[:, L.X_SW : L.X_SW + 3] = SW[idx]
    st[:, L.ST_WDOT : L.ST_WDOT + 3] = wd[idx]
    st[:, L.ST_WIND : L.ST_WIND + 3] = wind[idx]
    st[:, L.ST_FB : L.ST_FB + 3] = f_b[idx]
    st[:, L.ST_VA : L.ST_VA + 3] = rows[:, 9:12]
    st[:, L.ST_U : L.ST_U + 4] = urows
    return st


def _native_trim(tj: JsbsimTrim, row: Arr, omega: Arr, kind: str) -> Trim:
    x = _x_of(row, omega)
    if kind == "delta":
        da, de, dr = 0.5 * (row[13] - row[14]), 0.5 * (row[13] + row[14]), 0.0
    else:
        da, de, dr = float(row[13]), float(row[14]), float(row[15])
    return Trim(x, tj.u.copy(), tj.alpha, tj.beta, tj.theta, tj.phi, float(row[12]), da, de, dr,
                tj.airspeed)  # fmt: skip


def simulate_jsbsim(name: str, aircraft_dir: str | Path, model: str,
                    settings: SimSettings | None = None,
                    config: Path | None = None,
                    progress: ProgressFactory | None = None) -> JsbsimRun:  # fmt: skip
    """Fly scenario ``name`` with JSBSim model ``model`` of ``aircraft_dir`` (its flight config:
    ``config`` or ``configs/sim/jsbsim/<model>.yaml``). Deterministic in ``settings.seed``.
    Raises ``KeyError`` (unknown scenario), ``ValueError`` (bad settings, config),
    :class:`~vdm_estimator.sim.jsbsim_frames.JsbsimModelError` (model not found),
    :class:`SimulationError` (crash) and the trim / control-sign errors. ``progress`` makes
    the progress report of the flight (after trim and settling)."""
    import jsbsim

    check_model(Path(aircraft_dir), model)
    st = settings or SimSettings()
    if st.perturbation is not None:
        raise ValueError("--coef-error applies to our own engine only, not to --engine jsbsim")
    sc0 = get_scenario(name)
    sc: Scenario = replace(
        sc0, wind=with_overrides(sc0.wind, st.wind_speed, st.wind_dir_deg, st.turbulence)
    )
    duration = sc.duration_s if st.duration_s is None else float(st.duration_s)
    if not duration > 0.0:
        raise ValueError(f"simulate: duration must be > 0 s, got {duration}")
    ac = load_jsbsim_aircraft(model, config)
    imu_cfg = load_imu(st.imu or sc.imu)
    sens = sensors_with_latency(load_sensors(), st)
    imu_rate, sim_rate = step_rates(st, imu_cfg, sens)
    dt, se = 1.0 / sim_rate, sim_rate // imu_rate
    n_steps = int(round(duration * sim_rate))
    r_wind, r_clock = _rngs(st.seed, 2)
    wind = wind_series(sc.wind, n_steps + 1, dt, ac.airspeed, r_wind)
    lat0, lon0, ground = home_lla()
    h0 = ground + ac.height_agl
    lla0 = np.array([lat0, lon0, h0])
    d = ac.airspeed * ac.settle_s
    lla_s = _ned_to_lla(lla0, -d * math.cos(sc.heading0), -d * math.sin(sc.heading0), h0)

    adir = Path(aircraft_dir)
    fdm = open_fdm(adir, model, dt)
    fdm["ic/terrain-elevation-ft"] = ground / FT
    set_state(fdm, lla_s, (0.0, 0.05, sc.heading0),
              ac.airspeed * np.array([math.cos(sc.heading0), math.sin(sc.heading0), 0.0]),
              wind[0])  # fmt: skip
    for prop, val in ac.start_properties.items():
        fdm[prop] = val
    controls = detect_signs(fdm, ac, dt)
    tj = trim(fdm, controls, ac.airspeed, lla_s, sc.heading0, wind[0], dt)
    truth = _model(ac, adir / model / f"{model}.xml")
    reader = Reader(fdm, ac.propeller_rpm, [list(ac.deflections[s]) for s in ac.surfaces])
    fl0 = np.zeros(9)
    row0 = np.zeros(16)
    reader.step(fl0)
    reader.row(row0, controls.defl_sign)
    tr = _native_trim(tj, row0, fl0[3:6], ac.kind)
    legs = as_array(sc.mission(h0, ac.airspeed, sc.scale * ac.mission_scale))
    AP = autopilot_array(truth, tr, lla0, loop_leg=1 if len(legs) > 1 else 0)
    clock = make_clock(sens["autopilot_clock"], r_clock)
    tick = tick_steps(clock, n_steps, dt)
    fl = _Flyer(fdm, reader, controls, truth, AP, ground + FLOOR_AGL)
    s_ap = np.zeros(NS_AP)
    s_ap[S_HCMD] = h0
    u = tj.u.copy()
    _settle(fl, ac, lla0, sc.heading0, wind[0], u, s_ap, dt, clock.rate_hz)

    steps = np.zeros((n_steps + 1, 9))
    rows = np.zeros((n_steps // se + 1, 16))
    urows = np.zeros((len(rows), 4))
    cmds: list[list[float]] = []
    dt_ap = 1.0 / clock.rate_hz
    what = f"scenario {name!r} seed {st.seed} on JSBSim {model}"
    with (progress or silent)(f"simulate {name} (JSBSim {model})", duration) as bar:
        for k in range(n_steps + 1):
            fl.read(bool(tick[k]) or k % se == 0)
            steps[k] = fl.raw
            if tick[k]:
                fl.tick(k * dt, wind[k], legs, s_ap, dt_ap, u)
                cmds.append([float(k), k * dt, *u.tolist()])
            if k % se == 0:
                rows[k // se] = fl.row
                urows[k // se] = u
                fl.check(k * dt, what)
                bar.update(k * dt)
            if k < n_steps:
                reader.set_wind(wind[k + 1])
                fdm.run()
    store = _store(steps, rows, urows, wind, se, dt, ac.r_bI)
    run = SimRun(sc, st, truth, tr, clock, store, np.array(cmds), dt, se * dt, imu_cfg, sens,
                 h0, duration)  # fmt: skip
    return JsbsimRun(run, ac, adir, controls, tj, str(jsbsim.__version__))


def flight_info_jsbsim(jr: JsbsimRun) -> FlightInfo:
    """The :class:`FlightInfo` of a JSBSim flight (``extra`` as our engine's where it applies;
    no ``vdm_truth_coefficients``: JSBSim's aerodynamics are tables, not our model)."""
    run, ac, tr = jr.run, jr.aircraft, jr.run.trim
    outages = tuple((s, min(d, run.duration_s - s)) for s, d in run.scenario.outages
                    if s < run.duration_s)  # fmt: skip
    na = run.model.n_actuators
    extra: dict[str, str] = {
        "simulator": f"jsbsim {jr.version}",
        "jsbsim_model": ac.model,
        "jsbsim_aircraft_dir": str(jr.aircraft_dir),
        "jsbsim_flight_config": ac.source,
        "jsbsim_control_signs": json.dumps({s: [float(c), float(d)] for s, c, d in zip(
            ac.surfaces, jr.controls.cmd_sign, jr.controls.defl_sign, strict=True)}),
        "apriori_config": f"configs/{ac.platform_config}.yaml",
        "truth_config": run.model.source,
        "trim": json.dumps({"airspeed": tr.airspeed, "alpha": tr.alpha, "beta": tr.beta,
                            "theta": tr.theta, "phi": tr.phi, "n": tr.n,
                            "u": [float(v) for v in tr.u[:na]],
                            "residual": jr.jsb_trim.residual}),
        "lever_arms": json.dumps({"r_bI": ac.r_bI.tolist(), "r_bG": ac.r_bG.tolist(),
                                  "r_bP": ac.r_bP.tolist()}),
        "imu_model": str(run.imu_cfg["name"]),
        "imu_errors_truth": json.dumps(imu_error_summary(run)),
        "imu_rate_hz": repr(1.0 / run.dt_store),
        "sim_rate_hz": repr(1.0 / run.dt),
        "ap_clock": json.dumps({"offset_s": run.clock.offset_s, "drift_ppm": run.clock.drift * 1e6,
                                "rate_hz": run.clock.rate_hz, "jitter_s": run.clock.jitter_s}),
        "wind": json.dumps({"mean_n": list(run.scenario.wind.mean_n),
                            "variation": run.scenario.wind.variation,
                            "turbulence": run.scenario.wind.turbulence}),
        "wind_speed_mps": repr(float(np.hypot(*run.scenario.wind.mean_n[:2]))),
        "wind_dir_from_deg": repr(direction_from_deg(run.scenario.wind)),
        "gnss_latency": json.dumps(gnss_latency_summary(run)),
        "sim_settings": json.dumps({**run.settings.as_dict(), "engine": "jsbsim"}),
        "mission_scale": repr(run.scenario.scale * ac.mission_scale),
        "description": f"{run.scenario.description} (JSBSim {ac.model})",
    }  # fmt: skip
    return FlightInfo(run.scenario.name, ac.platform_config, t0_ns(), run.duration_s, outages,
                      run.settings.seed, extra)  # fmt: skip
