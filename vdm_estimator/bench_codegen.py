"""Benchmark of the generated VDM functions (median / p99 call time in microseconds).

Run: ``python -m vdm_estimator.bench_codegen`` (prints one line per function).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np

from vdm_estimator.layout import Arr, GenFn, Model, load_model

PLAT_VARIANTS = (("tp2", "full"), ("tp2", "reduced"), ("concordes", "full"),
                 ("concordes", "reduced"))  # fmt: skip


def _state(model: Model) -> tuple[Arr, Arr, Arr]:
    """A plausible cruise state (25 m/s north, 3 deg alpha), commands and parameters."""
    lay = model.layout
    x = np.zeros(lay.n_x)
    x[lay.sx("pos")] = [0.8, 0.1, 500.0]
    a = math.radians(3.0)
    x[lay.sx("quat")] = [math.cos(a / 2), 0.0, math.sin(a / 2), 0.0]
    x[lay.sx("vel")] = [25.0, 1.0, 0.5]
    x[lay.sx("omega")] = [0.02, -0.01, 0.03]
    x[lay.sx("wind")] = [2.0, -1.0, 0.0]
    x[lay.sx("act")][0] = 90.0
    if "coef" in lay.state_blocks:
        x[lay.sx("coef")] = 0.1
    p = np.full(len(model.p_names), 0.1)
    for name, val in (("m", 11.0), ("Ixx", 0.82), ("Iyy", 1.14), ("Izz", 1.76), ("rho", 1.2)):
        p[model.p_index(name)] = val
    for act in model.act_names:
        p[model.p_index(f"tau_{act}")] = 0.05
    return x, np.full(len(model.u_names), 0.2), p


def _time_fn(fn: GenFn, x: Arr, u: Arr, p: Arr, out: Arr, n: int) -> tuple[float, float]:
    fn(x, u, p, out)
    samples = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter_ns()
        fn(x, u, p, out)
        samples[i] = time.perf_counter_ns() - t0
    return float(np.median(samples)) / 1e3, float(np.percentile(samples, 99)) / 1e3


def bench_generated(
    n: int = 2000, models: tuple[tuple[str, str], ...] = PLAT_VARIANTS
) -> dict[str, dict[str, float]]:
    """Time every generated function; returns ``"<model>.<fn>" -> {"median_us", "p99_us"}``."""
    results: dict[str, dict[str, float]] = {}
    for plat, variant in models:
        m = load_model(plat, variant)
        lay = m.layout
        x, u, p = _state(m)
        fns: list[tuple[str, GenFn, tuple[int, ...]]] = [
            ("f", m.f, (lay.n_x,)),
            ("F", m.F, (lay.n_dx, lay.n_dx)),
            ("G", m.G, (lay.n_dx, m.n_w)),
        ]
        for s, d in m.sensor_dims.items():
            fns += [(f"h_{s}", m.h[s], (d,)), (f"H_{s}", m.H[s], (d, lay.n_dx))]
        for name, fn, shape in fns:
            med, p99 = _time_fn(fn, x, u, p, np.zeros(shape), n)
            results[f"{m.name}.{name}"] = {"median_us": med, "p99_us": p99}
    return results


def startup_times() -> dict[str, float]:
    """Seconds to import tp2_full and call every function once, in a fresh interpreter."""
    code = (
        "import time; t=time.perf_counter();"
        "from vdm_estimator.bench_codegen import _state;"
        "from vdm_estimator.layout import load_model;"
        "import numpy as np; m=load_model('tp2','full'); x,u,p=_state(m); L=m.layout;"
        "m.f(x,u,p,np.zeros(L.n_x)); m.F(x,u,p,np.zeros((L.n_dx,L.n_dx)));"
        "m.G(x,u,p,np.zeros((L.n_dx,m.n_w)));"
        "[(m.h[s](x,u,p,np.zeros(d)), m.H[s](x,u,p,np.zeros((d,L.n_dx))))"
        " for s,d in m.sensor_dims.items()];"
        "print(time.perf_counter()-t)"
    )
    t = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return {"tp2_full_start_s": float(t.stdout.strip())}


def main() -> int:
    """Print the benchmark table and the (cached) start-up time."""
    for name, r in bench_generated().items():
        print(f"{name:32s} median {r['median_us']:7.2f} us   p99 {r['p99_us']:7.2f} us")
    print(startup_times())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
