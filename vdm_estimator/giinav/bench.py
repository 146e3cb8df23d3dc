"""Offline throughput benchmark of GiiNav (100 Hz IMU, 10 Hz GNSS position + velocity).

``bench_giinav()`` returns real-time factors for the per-sample API (``process_imu`` per sample,
as a live service would call it), the batched replay (``process_imu_batch`` between GNSS
epochs), the wind dead-reckoning variant with 10 Hz airspeed, and the delayed-GNSS path.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from typing import Any

import numpy as np

from vdm_estimator.giinav.config import GiiNavConfig, ImuNoise
from vdm_estimator.giinav.navigator import GiiNav
from vdm_estimator.giinav.testing import Truth, generate, imu_errors, manoeuvring_profile

_LLA0 = np.array([np.radians(46.5), np.radians(6.6), 600.0])


def _data(duration_s: float) -> tuple[Truth, np.ndarray, np.ndarray]:
    truth = generate(manoeuvring_profile(duration_s, seed=2), duration_s, _LLA0)
    f, w, _, _ = imu_errors(truth, ImuNoise.low_cost_mems(), np.random.default_rng(0))
    return truth, f, w


def _run(
    truth: Truth, f: np.ndarray, w: np.ndarray, cfg: GiiNavConfig, batch: bool, latency_ns: int = 0
) -> tuple[float, float]:
    nav = GiiNav(cfg)
    nav.initialise(int(truth.t_ns[0]), truth.lla[0], truth.v_n[0], truth.q_nb[0])
    sig_p, sig_v = np.array([1.0, 1.0, 2.0]), np.full(3, 0.05)
    lag = latency_ns // int(truth.t_ns[1] - truth.t_ns[0])
    t0 = time.perf_counter()
    c0 = time.process_time()
    prev = 0
    for j, k in enumerate(truth.gnss_idx):
        kk = min(int(k) + lag, f.shape[0])
        if batch:
            nav.process_imu_batch(truth.t_ns[prev + 1 : kk + 1], f[prev:kk], w[prev:kk])
        else:
            for i in range(prev, kk):
                nav.process_imu(int(truth.t_ns[i + 1]), f[i], w[i])
        prev = kk
        t = int(truth.t_ns[k])
        nav.process_gnss_pos(t, truth.gnss_lla[j], sig_p)
        nav.process_gnss_vel(t, truth.gnss_v_n[j], sig_v)
        if cfg.wind_states:
            nav.process_airspeed(t, float(truth.tas[k]))
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    dur = (truth.t_ns[-1] - truth.t_ns[0]) * 1e-9
    return float(dur / wall), float(dur / max(cpu, 1e-9))


def _best(*args: Any, repeat: int = 3) -> dict[str, float]:
    runs = [_run(*args) for _ in range(repeat)]
    return {"rtf_wall": max(r[0] for r in runs), "rtf_cpu": max(r[1] for r in runs)}


def bench_giinav(duration_s: float = 120.0) -> dict[str, Any]:
    """Real-time factors (data seconds per second) of the GiiNav variants, best of 3 runs.

    ``rtf_wall`` uses wall time, ``rtf_cpu`` this process's CPU time (less sensitive to other
    load on a shared machine).
    """
    truth, f, w = _data(duration_s)
    cfg = GiiNavConfig(imu=ImuNoise.low_cost_mems())
    wind = dataclasses.replace(cfg, wind_states=True)
    _run(truth, f[:2000], w[:2000], cfg, True)  # JIT warm-up (numba cache)
    out: dict[str, Any] = {
        "duration_s": duration_s,
        "imu_hz": 100.0,
        "gnss_hz": 10.0,
        "per_sample": _best(truth, f, w, cfg, False),
        "batch": _best(truth, f, w, cfg, True),
        "batch_wind_airspeed": _best(truth, f, w, wind, True),
        "per_sample_gnss_200ms_late": _best(truth, f, w, cfg, False, 200_000_000),
    }
    out["target_rtf"] = 200.0
    return out


def add_parser(subparsers: Any) -> None:
    """Register ``bench-giinav`` on an argparse subparsers object."""
    p = subparsers.add_parser("bench-giinav", help="GiiNav offline throughput benchmark")
    p.add_argument("--duration", type=float, default=120.0, help="simulated flight [s]")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """CLI entry: print the benchmark dictionary as JSON."""
    print(json.dumps(bench_giinav(float(args.duration)), indent=2))
    return 0


if __name__ == "__main__":
    print(json.dumps(bench_giinav(), indent=2))
