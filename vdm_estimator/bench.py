"""``vdmnav bench [--json]``: speed of the VDM filter (VDMNav Table II) on this machine.

Prints one JSON object (issue 3, section 7)::

    {"platform": "tp2",
     "full": {"n_state": 47, "predict_ms": {"median", "p99"}, "update_imu_ms": {..},
              "update_gnss_ms": {..}},
     "reduced": {"n_state": 26, ...},
     "switch_ms": {"median", "p99"}, "offline_realtime_factor": ..,
     "offline_realtime_factor_runs": [..], "offline_cpu_factor": ..}

GNSS = position and velocity updates together. States come from a synthetic flight
(:mod:`vdm_estimator.core.synthetic`); updates are forced (no gate) so every call does the work.
The offline factors replay the whole synthetic flight (GiiNav + VDM, 100 Hz IMU) several times:
``offline_realtime_factor`` is flight seconds per wall second of the best run (each run is in
``offline_realtime_factor_runs``), ``offline_cpu_factor`` per CPU second of the process.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from shared import keys
from vdm_estimator.config import PlatformConfig, load_platform_config
from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm, make_reducer
from vdm_estimator.navigate import run_navigation
from vdm_estimator.platforms import load_platform
from vdm_estimator.platforms.base import VdmPlatform


def _stats(samples_s: list[float]) -> dict[str, float]:
    a = np.array(samples_s) * 1e3
    return {"median": round(float(np.median(a)), 4), "p99": round(float(np.percentile(a, 99)), 4)}


def _time(fn: Callable[[], None], n: int) -> list[float]:
    fn()
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


class TruthInit:
    """A conventional-solution stand-in built from the synthetic truth (for the benchmark)."""

    def __init__(self, pl: VdmPlatform, fl: SyntheticFlight, k: int) -> None:
        L, x = pl.layout, fl.x[k]
        self.t_ns = int(fl.t_ns[k])
        self.lla, self.v_n, self.q_nb = x[L.sx("pos")], x[L.sx("vel")], x[L.sx("quat")]
        self.bias_f, self.bias_w = fl.bias_f, fl.bias_w
        self.covariance = np.diag([1.0] * 3 + [0.01] * 3 + [1e-4] * 3 + [1e-4] * 3 + [1e-8] * 3)
        self.wind_n: np.ndarray | None = None
        self.wind_cov: np.ndarray | None = None


def _layout_bench(rm: ResourceManager, fl: SyntheticFlight, n: int) -> dict[str, Any]:
    ekf: EKF = rm.ekf
    imu = next(m for s, _, m in fl.messages if s == keys.IMU)
    gp = next(m for s, _, m in fl.messages if s == keys.GNSS_POS)
    gv = next(m for s, _, m in fl.messages if s == keys.GNSS_VEL)
    si, sp, sv = rm.streams["imu"], rm.streams["gnss_pos"], rm.streams["gnss_vel"]
    zi, Ri = si.sensor.measurement(imu)
    zp, Rp = sp.sensor.measurement(gp)
    zv, Rv = sv.sensor.measurement(gv)
    u = fl.u[0]
    x0, P0 = ekf.x.copy(), ekf.P.copy()

    def reset() -> None:
        ekf.x[:] = x0
        ekf.P[:] = P0

    def upd_imu() -> None:
        ekf.update(si.sensor, zi, Ri, u, si.y, si.H, force=True)

    def upd_gnss() -> None:
        ekf.update(sp.sensor, zp, Rp, u, sp.y, sp.H, force=True)
        ekf.update(sv.sensor, zv, Rv, u, sv.y, sv.H, force=True)

    res: dict[str, Any] = {"n_state": ekf.platform.n_x}
    for key, fn in (
        ("predict_ms", lambda: ekf.predict(u, rm.dt)),
        ("update_imu_ms", upd_imu),
        ("update_gnss_ms", upd_gnss),
    ):
        samples = []
        for _ in range(n):
            reset()
            samples.extend(_time(fn, 1))
        res[key] = _stats(samples)
    reset()
    return res


def replay(rm: ResourceManager, fl: SyntheticFlight, t_end_ns: int) -> None:
    """Push the synthetic flight's commands, IMU and GNSS after the filter's start and up to
    ``t_end_ns`` into ``rm``, stepping it at each stamp."""
    names = {keys.IMU: "imu", keys.GNSS_POS: "gnss_pos", keys.GNSS_VEL: "gnss_vel"}
    for s, t, m in fl.messages:
        if t > t_end_ns:
            break
        if t <= rm.t0_ns:
            continue
        if s == keys.CC:
            rm.push_command(t, np.array(m.u))  # type: ignore[attr-defined]
        elif s in names:
            z, R = rm.streams[names[s]].sensor.measurement(m)
            rm.push_measurement(names[s], t, z, R)
        rm.step(t)


def bench(
    cfg: PlatformConfig,
    n: int = 300,
    n_switch: int = 5,
    flight_s: float = 120.0,
    n_offline: int = 3,
) -> dict[str, Any]:
    """Run the benchmark; returns the JSON-ready dict."""
    full = load_platform(cfg)
    fl = simulate(full, max(flight_s, 3.0), seed=1, settle_s=10.0)
    out: dict[str, Any] = {"platform": cfg.name}
    init = TruthInit(full, fl, 0)
    rm = build_vdm(cfg, init, fl.u[0], reduce_after_s=-1.0)
    replay(rm, fl, int(fl.t_ns[0]) + 2 * 10**9)
    out["full"] = _layout_bench(rm, fl, n)
    rm.switch_now(make_reducer(full))
    out["reduced"] = _layout_bench(rm, fl, n)
    sw = []
    for _ in range(n_switch):  # switch with a full saved-state buffer (retention)
        rm = build_vdm(cfg, init, fl.u[0], reduce_after_s=-1.0)
        factory = make_reducer(full)
        replay(rm, fl, int(fl.t_ns[0]) + round((cfg.filter.retention_s + 0.5) * 1e9))
        rm.switch_now(factory)
        sw.append(rm.switch_log[-1][1])
    out["switch_ms"] = _stats(sw)
    out.update(_offline(cfg, fl, flight_s, n_offline))
    return out


def _offline(
    cfg: PlatformConfig, fl: SyntheticFlight, flight_s: float, runs: int
) -> dict[str, Any]:
    """Whole-flight replay (GiiNav + VDM, reduction half way) ``runs`` times: flight seconds per
    wall second (best run: other jobs on a shared machine only ever slow a run down; every run
    is listed) and per CPU second of this process (one core)."""
    walls, cpus = [], []
    for _ in range(max(runs, 1)):
        t, c = time.perf_counter(), time.process_time()
        run_navigation(fl.messages, cfg, [], reduce_after_s=flight_s / 2)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return {
        "offline_realtime_factor": round(flight_s / min(walls), 1),
        "offline_realtime_factor_runs": [round(flight_s / w, 1) for w in walls],
        "offline_cpu_factor": round(flight_s / min(cpus), 1),
    }


def add_parser(subparsers: Any) -> None:
    """Register ``bench`` on an argparse sub-parser collection."""
    p = subparsers.add_parser("bench", help="time the VDM filter (Table II)")
    p.add_argument("--json", action="store_true", help="print only the JSON object")
    p.add_argument("--config", default="tp2", help="platform config (name or path)")
    p.add_argument("-n", type=int, default=300, help="samples per timing")
    p.add_argument("--flight-s", type=float, default=120.0, help="synthetic flight length [s]")
    p.add_argument("--offline-runs", type=int, default=3, help="whole-flight replays (best kept)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``vdmnav bench``."""
    res = bench(
        load_platform_config(args.config),
        n=args.n,
        flight_s=args.flight_s,
        n_offline=getattr(args, "offline_runs", 3),
    )
    if args.json:
        print(json.dumps(res))
    else:
        print(json.dumps(res, indent=2))
    return 0
