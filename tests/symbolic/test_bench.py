"""The benchmark runs and reports every generated function (no timing asserts)."""

from __future__ import annotations

import math

from vdm_estimator.bench_codegen import bench_generated


def test_bench_reports_median_and_p99_per_function() -> None:
    res = bench_generated(n=20, models=(("tp2", "reduced"),))
    assert {"tp2_reduced.f", "tp2_reduced.F", "tp2_reduced.H_imu"} <= set(res)
    assert len(res) == 3 + 2 * 6
    for r in res.values():
        assert math.isfinite(r["median_us"]) and r["p99_us"] >= r["median_us"] > 0.0
