"""Run every requested method over one flight and gather a solution file.

Methods (``docs/solution-format.md``): ``vdm`` (the configured VDM filter, state reduction
included), ``vdm_full`` (never reduced), ``vdm_airspeed`` (pitot airspeed fused as a
complementary sensor), ``ins`` (GiiNav with GNSS withheld in outages: inertial coasting) and
``dead_reckoning`` (GiiNav with wind states fusing airspeed and zero sideslip). GNSS is withheld
from every method during the outages.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import time
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from shared import keys
from shared.flightlog import FlightLog
from shared.messages import Airspeed, GnssPos, GnssVel, ImuSample
from shared.progress import ProgressFactory, ProgressFn, silent
from vdm_estimator.config import PlatformConfig
from vdm_estimator.core.health import FLAGS, RESET_FLAGS, flag_names
from vdm_estimator.giinav.baselines import SensorEvent, run_events, wind_dead_reckoning
from vdm_estimator.giinav.config import GiiNavConfig, ImuNoise
from vdm_estimator.navigate import NIS_STREAMS, run_navigation
from vdm_estimator.outages import outage_windows_ns
from vdm_estimator.sensor_sigma import GnssSigmas
from vdm_estimator.solution import Solution

VDM_VARIANTS = ("vdm", "vdm_full", "vdm_airspeed")


def _layouts(platform: str) -> dict[int, Any]:
    """Generated module of each layout of model ``platform`` (``cfg.model``), keyed by its
    state size."""
    mods = [
        importlib.import_module(f"vdm_estimator.generated.{platform}_{v}")
        for v in ("full", "reduced")
    ]
    return {int(m.N_X): m for m in mods}


def coef_column_names(platform: str) -> list[str]:
    """Names of the solution's ``coef`` columns: the full layout's coefficient order (the
    generated model's, not the order of the configuration's YAML keys)."""
    full = max(_layouts(platform).values(), key=lambda m: m.N_X)
    return list(full.COEF_NAMES)


def vdm_arrays(raw: dict[str, Any], platform: str) -> dict[str, np.ndarray]:
    """Solution arrays of one VDM run: pose, state size, timing, wind and coefficients
    (with 1-sigma) pulled out of the padded state by the generated layouts."""
    t = raw["t_ns"]
    n = len(t)
    state, cov, n_state = raw["state"], raw["cov_diag"], raw["n_state"]
    lay = _layouts(platform)
    full = max(lay.values(), key=lambda m: m.N_X)
    n_c = full.STATE_BLOCKS["coef"][1]
    wind = np.full((n, 3), np.nan)
    wind_sd = np.full((n, 3), np.nan)
    coef = np.full((n, n_c), np.nan)
    coef_sd = np.full((n, n_c), np.nan)
    sigma = np.full((n, 9), np.nan)
    for size, mod in lay.items():
        rows = n_state == size
        a, k = mod.STATE_BLOCKS["wind"]
        wind[rows] = state[rows, a : a + k]
        a, k = mod.ERROR_BLOCKS["wind"]
        wind_sd[rows] = np.sqrt(cov[rows, a : a + k])
        for j, blk in enumerate(("pos", "vel", "att")):
            a, k = mod.ERROR_BLOCKS[blk]
            sigma[rows, 3 * j : 3 * j + 3] = np.sqrt(cov[rows, a : a + k])
        if "coef" in mod.STATE_BLOCKS:
            a, k = mod.STATE_BLOCKS["coef"]
            coef[rows] = state[rows, a : a + k]
            a, k = mod.ERROR_BLOCKS["coef"]
            coef_sd[rows] = np.sqrt(cov[rows, a : a + k])
    # after the reduction the coefficients are frozen at their last estimate (sigma: none)
    last = np.nonzero(n_state == full.N_X)[0]
    if len(last):
        coef[last[-1] + 1 :] = coef[last[-1]]
    step_ms = _per_epoch_step_ms(t, raw)
    return {
        "t_ns": t, "lla": raw["lla"], "v_n": raw["v_n"], "q_nb": raw["q_nb"],
        "n_state": n_state, "step_ms": step_ms, "sigma": sigma, "wind_n": wind,
        "wind_sigma": wind_sd, "coef": coef, "coef_sigma": coef_sd,
        "health": raw["health"], "mode": raw["mode"], "nis": raw["nis"],
    }  # fmt: skip


def health_summary(raw: dict[str, Any]) -> dict[str, Any]:
    """Integrity of one VDM run (``core/health.py``): health resets (time, flags), the fraction
    of epochs flagged unhealthy (a non-advisory flag set), and per flag the fraction of epochs
    it was set."""
    flags = np.asarray(raw.get("health", np.zeros(0)), dtype=np.int64)
    n = max(len(flags), 1)
    resets = np.asarray(raw.get("health_resets", np.zeros((0, 2))), dtype=np.int64)
    return {
        "epochs": int(len(flags)),
        # advisory flags (coefficients far from their priors, a faulty aiding sensor) are
        # reported per flag but do not make an epoch unhealthy
        "unhealthy_fraction": float(np.count_nonzero(flags & RESET_FLAGS) / n),
        "flags": {k: float(np.count_nonzero(flags & b) / n) for k, b in FLAGS.items()},
        "resets": [[int(t), flag_names(int(f))] for t, f in resets],
        "guard_resets": int(raw.get("n_resets", 0)),
    }


def _per_epoch_step_ms(t_ns: np.ndarray, raw: dict[str, Any]) -> np.ndarray:
    """Wall time per epoch [ms]: each ``step()`` call's wall time spread over its new epochs."""
    st, ep, wall = raw["step_t_ns"], raw["step_epochs"], raw["step_wall_s"]
    out = np.full(len(t_ns), np.nan)
    if len(st) == 0 or len(t_ns) == 0:
        return out
    per = 1e3 * wall / np.maximum(ep, 1)
    idx = np.clip(np.searchsorted(st, t_ns), 0, len(st) - 1)
    out[:] = per[idx]
    return out


def _events(
    flight: FlightLog, cfg: PlatformConfig, progress: ProgressFn | None = None
) -> Iterator[SensorEvent]:
    """The flight's IMU, GNSS and airspeed samples as GiiNav events, in arrival order (GNSS
    sigmas by the rule of :mod:`vdm_estimator.sensor_sigma`); ``progress`` gets each
    sample's ``t_ns``."""
    sig = GnssSigmas(cfg)
    suffixes = (keys.IMU, keys.GNSS_POS, keys.GNSS_VEL, keys.AIRSPEED)
    last_imu = -1
    for _, _, m in flight.messages(suffixes):
        if progress is not None:
            progress(m.t_ns)
        if isinstance(m, ImuSample):
            if m.t_ns > last_imu:  # GiiNav needs increasing IMU time
                last_imu = m.t_ns
                yield SensorEvent(m.t_ns, "imu", np.array(m.f_b), np.array(m.omega_b))
        elif isinstance(m, GnssPos):
            yield SensorEvent(m.t_ns, "gnss_pos", np.array(m.lla), sig.position(m.sigma_ned))
        elif isinstance(m, GnssVel):
            yield SensorEvent(m.t_ns, "gnss_vel", np.array(m.v_n), sig.velocity(m.sigma_n))
        elif isinstance(m, Airspeed):
            yield SensorEvent(m.t_ns, "airspeed", np.array([m.tas_mps]))


def _imu_noise(flight: FlightLog, imu: str | None) -> ImuNoise:
    if imu is None:
        settings = json.loads(flight.info.extra.get("sim_settings", "{}"))
        imu = settings.get("imu") or "stim318"
    return ImuNoise.low_cost_mems() if imu == "mems" else ImuNoise.stim318()


def _with_airspeed(cfg: PlatformConfig) -> PlatformConfig:
    sensors = dict(cfg.sensors)
    sensors["airspeed"] = dataclasses.replace(sensors["airspeed"], enabled=True)
    return dataclasses.replace(cfg, sensors=sensors)


def navigate_methods(
    flight: FlightLog,
    cfg: PlatformConfig,
    spans: Sequence[tuple[float, float]],
    methods: Sequence[str],
    reduce_after_s: float | None = None,
    imu: str | None = None,
    progress: ProgressFactory | None = None,
) -> Solution:
    """Run ``methods`` over ``flight`` with GNSS withheld in ``spans`` ((start_s, duration_s)).
    ``progress`` makes the progress report of each pass over the flight (default: none)."""
    info = flight.info
    make = progress or silent
    n_pass = sum(1 for m in methods if m in VDM_VARIANTS) or int("ins" in methods)
    n_pass += int("dead_reckoning" in methods)
    k_pass = 0

    def label(name: str) -> str:
        nonlocal k_pass
        k_pass += 1
        return f"navigate {name} ({k_pass}/{n_pass})"

    outages = outage_windows_ns(info.t0_ns, spans)
    noise = _imu_noise(flight, imu)
    lever = tuple(g - i for g, i in zip(cfg.r_bG, cfg.r_bI, strict=True))
    gcfg = GiiNavConfig(imu=noise, lever_gnss=lever)  # type: ignore[arg-type]
    truth = json.loads(info.extra.get("vdm_truth_coefficients", "{}"))
    meta: dict[str, Any] = {
        "scenario": info.scenario, "platform": cfg.name, "t0_ns": info.t0_ns,
        "outages": [list(s) for s in spans], "coef_names": coef_column_names(cfg.model),
        "coef_truth": {k: v for k, v in truth.items() if k in cfg.coefficient_names},
        "wall_s": {}, "stats": {},
    }  # fmt: skip
    sol = Solution(meta)
    for name in (m for m in methods if m in VDM_VARIANTS or m == "ins"):
        if name == "ins" and any(m in VDM_VARIANTS for m in methods):
            continue  # every VDM run carries GiiNav's coasting solution
        vcfg = _with_airspeed(cfg) if name == "vdm_airspeed" else cfg
        reduce = -1.0 if name == "vdm_full" else reduce_after_s
        t = time.perf_counter()
        with make(label(name), info.duration_s) as bar:
            raw = run_navigation(flight.messages(), vcfg, outages, reduce, None, gcfg,
                                 bar.callback(info.t0_ns))  # fmt: skip
        meta["wall_s"][name] = time.perf_counter() - t
        if name in VDM_VARIANTS and len(raw["t_ns"]):
            sol.add(name, **vdm_arrays(raw, cfg.model))
            meta.setdefault("health", {})[name] = health_summary(raw)
            meta["nis_streams"] = list(NIS_STREAMS)
            meta["nis_gates"] = raw.get("nis_gates", {})
            if "stats_full" in raw:
                meta["stats"][name] = raw["stats_full"]
                meta.setdefault("n_resets", {})[name] = raw["n_resets"]
                meta.setdefault("switch_epochs", {})[name] = [int(k) for k in raw["switch_epochs"]]
        if "ins" in methods and "ins" not in sol.methods and len(raw["giinav_t_ns"]):
            sol.add("ins", t_ns=raw["giinav_t_ns"], lla=raw["giinav_lla"], v_n=raw["giinav_v_n"],
                    q_nb=raw["giinav_q_nb"], sigma=raw["giinav_sigma_pos"])  # fmt: skip
    if "dead_reckoning" in methods:
        t = time.perf_counter()
        with make(label("dead_reckoning"), info.duration_s) as bar:
            events = _events(flight, cfg, bar.callback(info.t0_ns))
            res = run_events(wind_dead_reckoning(gcfg), events, outages)
        meta["wall_s"]["dead_reckoning"] = time.perf_counter() - t
        ok = res.aligned
        sol.add("dead_reckoning", t_ns=res.t_ns[ok], lla=res.lla[ok], v_n=res.v_n[ok],
                q_nb=res.q_nb[ok], sigma=res.pos_sigma[ok])  # fmt: skip
    return sol
