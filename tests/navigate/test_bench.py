"""``vdmnav bench``: the JSON object of issue 3 sec. 7 (shape only; numbers are not asserted)."""

from __future__ import annotations

import json

from vdm_estimator.bench import bench
from vdm_estimator.config import load_platform_config


def test_bench_json_has_every_field_and_one_entry_per_offline_run() -> None:
    res = bench(load_platform_config("tp2"), n=3, n_switch=1, flight_s=12.0, n_offline=2)
    json.dumps(res)  # JSON-ready
    assert res["platform"] == "tp2"
    assert res["full"]["n_state"] > res["reduced"]["n_state"]
    for part in ("full", "reduced"):
        for key in ("predict_ms", "update_imu_ms", "update_gnss_ms"):
            assert set(res[part][key]) == {"median", "p99"}
    assert len(res["offline_realtime_factor_runs"]) == 2
    assert res["offline_realtime_factor"] == max(res["offline_realtime_factor_runs"])
    assert res["offline_cpu_factor"] > 0
