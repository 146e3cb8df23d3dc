"""``python -m services.bench soak``: the slope / series logic, and a short real replay through
the whole graph (real processes, real Zenoh over loopback) sampled every 2 s."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from services.soak import RssSeries, run_soak, slope_mb_per_min, vm_rss_mb
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

DURATION_S, SPEED, EVERY_S, WARMUP_S = 24.0, 3.0, 2.0, 4.0
SERVICES = ("router", "recorder", "gcs_bridge", "time_sync", "giinav", "vdm")


def test_slope_is_least_squares_in_mb_per_min() -> None:
    t = np.arange(0.0, 600.0, 30.0)
    rss = 100.0 + 1.75 * t / 60.0 + np.where(np.arange(t.size) % 2, 0.2, -0.2)
    assert math.isclose(slope_mb_per_min(t, rss), 1.75, abs_tol=0.01)
    rss[3] = math.nan  # a sample of a dead process is left out
    assert math.isclose(slope_mb_per_min(t, rss), 1.75, abs_tol=0.02)
    assert math.isnan(slope_mb_per_min(t[:1], rss[:1]))


def test_series_keeps_one_sample_per_process_and_time() -> None:
    s = RssSeries()
    s.sample(0.0, {"me": os.getpid(), "gone": None})
    s.sample(60.0, {"me": os.getpid(), "gone": None, "late": os.getpid()})
    s.sample(120.0, {"me": os.getpid()})
    assert s.t_s == [0.0, 60.0, 120.0]
    assert all(len(col) == 3 for col in s.rss_mb.values())
    assert math.isnan(s.rss_mb["late"][0]) and math.isnan(s.rss_mb["late"][2])
    assert math.isnan(vm_rss_mb(2**22 + 12345))  # beyond pid_max: no such process
    summary = s.summary(warmup_s=30.0)
    assert summary["me"]["n"] == 2 and math.isfinite(summary["me"]["slope_mb_min"])
    assert summary["gone"]["n"] == 0 and math.isnan(summary["gone"]["start_mb"])


def test_soak_of_a_short_replay(tmp_path: Path) -> None:
    flight = tmp_path / "short.mcap"
    settings = SimSettings(seed=3, duration_s=DURATION_S, imu_rate_hz=100)
    write_flight(simulate("short", settings), flight)
    res = run_soak(flight, SPEED, tmp_path / "graph", EVERY_S, WARMUP_S)
    assert res["replay_finished"], res
    assert all(c == 0 for c in res["codes"].values()), res["codes"]
    t = np.asarray(res["t_s"])
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert len(t) >= int(res["wall_s"] / EVERY_S), t  # every period sampled, plus the end
    assert np.all(np.diff(t)[:-1] < EVERY_S + 1.0), t
    after = int(np.sum(t >= WARMUP_S))
    for name in SERVICES:  # running from the first sample to the last
        col = np.asarray(res["rss_mb"][name])
        assert col.shape == t.shape and np.all(np.isfinite(col)) and np.all(col > 10), name
        s = res["summary"][name]
        assert s["n"] == after and math.isfinite(s["slope_mb_min"]), (name, s)
        assert s["end_mb"] == col[-1]
    assert math.isnan(res["rss_mb"]["ingest"][-1])  # ingest exits at the replay's end
    assert {"vdm", "giinav", "gcs_bridge"} <= res["inbox_peak"].keys()
    assert set(SERVICES) - {"router"} <= res["dropped"].keys()


def test_speed_verdict_needs_half_the_inbox_free() -> None:
    from services.bench import verdict

    assert verdict({"vdm": 0, "giinav": 0}, {"vdm": 49_999, "giinav": 10}, 100_000) == "lossless"
    assert verdict({"vdm": 0}, {"vdm": 50_000}, 100_000) == "lossless, margin under 50 %"
    assert verdict({"vdm": 3, "giinav": 0}, {"vdm": 100}, 100_000) == "lossy"
    assert verdict({"vdm": -1}, {}, 100_000) == "lossy"  # a service that reported no status
