"""Outage metrics and the wind floor on synthetic trajectories with analytic answers."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from shared import earth
from vdm_estimator.core.health import FLAGS
from vdm_estimator.evaluation.floor import wind_floor_trajectory, wind_hold_trajectory
from vdm_estimator.evaluation.metrics import NS, outage_metrics
from vdm_estimator.evaluation.plots import write_plots
from vdm_estimator.evaluation.report import evaluate, markdown_table
from vdm_estimator.evaluation.trajectory import Trajectory, ned_error
from vdm_estimator.solution import Solution, SolutionError, load_solution

T0 = 1_400_000_000 * NS
ORIGIN = np.array([math.radians(46.5), math.radians(6.6), 600.0])


def _line(n_s: float = 900.0, rate: float = 20.0, wind: np.ndarray | None = None) -> Trajectory:
    """Straight flight north-east at 20 m/s, sampled at ``rate`` Hz."""
    t = np.arange(0.0, n_s, 1.0 / rate)
    v = np.array([15.0, 12.0, -0.5])
    ned = t[:, None] * v[None, :]
    lla = earth.ned_to_lla_many(ned, ORIGIN)
    w = np.zeros_like(ned) if wind is None else wind
    return Trajectory("reference", T0 + (t * NS).astype(np.int64), lla, np.tile(v, (len(t), 1)), w)


def _shifted(ref: Trajectory, name: str, offset_ned: np.ndarray) -> Trajectory:
    """``ref`` displaced by a per-sample NED offset (N, 3)."""
    lla = np.array([earth.ned_to_lla(d, p) for d, p in zip(offset_ned, ref.lla, strict=True)])
    return Trajectory(name, ref.t_ns, lla)


def test_ned_error_of_known_offsets() -> None:
    ref = _line(10.0)
    off = np.tile([3.0, -4.0, 2.0], (len(ref.t_ns), 1))
    e = ned_error(_shifted(ref, "x", off).lla, ref.lla)
    assert np.allclose(e, off, atol=2e-3)


def test_constant_offset_and_linear_drift() -> None:
    ref = _line()
    t_s = (ref.t_ns - T0) / NS
    a, b = 300.0, 600.0
    # linear drift of 1 m/s (east) during the outage, none before or after
    drift = np.where((t_s >= a) & (t_s <= b), t_s - a, 0.0)
    off = np.stack([np.zeros_like(t_s), drift, np.zeros_like(t_s)], axis=1)
    sol = _shifted(ref, "ins", off)
    m = outage_metrics(sol, ref, T0 + int(a * NS), T0 + int(b * NS))
    assert m.max_h_m == pytest.approx(300.0, rel=1e-3)
    assert m.end_h_m == pytest.approx(300.0, rel=1e-3)
    assert m.rms_h_m == pytest.approx(300.0 / math.sqrt(3.0), rel=1e-2)
    # a tangent-plane offset of d metres drops below the ellipsoid by d^2 / 2R (7 mm at 300 m)
    assert m.rms_v_m == pytest.approx(0.0, abs=0.01)
    assert m.reconverge_s is not None and m.reconverge_s <= 0.06


def test_reconvergence_time_of_an_exponential_decay() -> None:
    ref = _line()
    t_s = (ref.t_ns - T0) / NS
    a, b = 300.0, 420.0
    err = np.where(t_s < a, 1.0, np.where(t_s <= b, 100.0, 100.0 * np.exp(-(t_s - b) / 10.0)))
    err = np.maximum(err, np.where(t_s > b, 1.0, 0.0))
    sol = _shifted(ref, "vdm", np.stack([err, 0 * err, 0 * err], axis=1))
    m = outage_metrics(sol, ref, T0 + int(a * NS), T0 + int(b * NS))
    # back under 2 x 1 m when 100 exp(-t/10) < 2  ->  t = 10 ln 50 = 39.1 s
    assert m.reconverge_s == pytest.approx(10.0 * math.log(50.0), abs=0.1)


def test_never_reconverges_gives_none() -> None:
    ref = _line(500.0)
    t_s = (ref.t_ns - T0) / NS
    off = np.stack([np.where(t_s > 100.0, 50.0, 0.5), 0 * t_s, 0 * t_s], axis=1)
    m = outage_metrics(_shifted(ref, "x", off), ref, T0 + 100 * NS, T0 + 200 * NS)
    assert m.reconverge_s is None


def test_wind_floor_is_zero_for_constant_wind_and_matches_analytic_for_a_step() -> None:
    n = int(900 * 20)
    wind = np.tile([4.0, -3.0, 0.0], (n, 1))
    ref = _line(wind=wind)
    a, b = T0 + 300 * NS, T0 + 600 * NS
    floor = wind_floor_trajectory(ref, a, b)
    m = outage_metrics(floor, ref, a, b)
    assert m.max_h_m < 0.05
    # a 2 m/s north wind step in the middle of a 300 s outage:
    t_s = (ref.t_ns - T0) / NS
    wind2 = wind.copy()
    wind2[t_s >= 450.0, 0] += 2.0
    ref2 = _line(wind=wind2)
    m2 = outage_metrics(wind_floor_trajectory(ref2, a, b), ref2, a, b)
    # analytic: A(tau) = 2 max(tau - 150, 0); w_c = sum A tau / sum tau^2 over [0, 300]
    tau = np.linspace(0, 300, 6001)
    big_a = 2 * np.maximum(tau - 150, 0)
    wc = np.sum(big_a * tau) / np.sum(tau**2)
    e = big_a - wc * tau
    assert m2.rms_h_m == pytest.approx(float(np.sqrt(np.mean(e**2))), rel=0.02)
    assert m2.rms_h_m > 10.0


def test_held_wind_oracle_pays_for_a_wind_change_the_floor_hides() -> None:
    # Given a constant wind that steps +1.5 m/s North exactly at the outage start
    n = int(900 * 20)
    t_s = np.arange(n) * 0.05
    wind = np.tile([4.0, -3.0, 0.0], (n, 1))
    wind[t_s >= 300.0, 0] += 1.5
    ref = _line(wind=wind)
    a, b = T0 + 300 * NS, T0 + 600 * NS
    # When both oracles fly the 300 s outage
    hold = outage_metrics(wind_hold_trajectory(ref, a, b), ref, a, b)
    floor = outage_metrics(wind_floor_trajectory(ref, a, b), ref, a, b)
    # Then the floor (best constant wind of the outage itself) sees no error, the held-wind
    # oracle the 1.5 m/s it could not know: 1.5 t, RMS 1.5 * 300 / sqrt(3), end 450 m
    assert floor.max_h_m < 0.05
    assert hold.end_h_m == pytest.approx(450.0, rel=0.01)
    assert hold.rms_h_m == pytest.approx(1.5 * 300 / math.sqrt(3), rel=0.02)
    # And an outage at the very start of the reference has no held-wind oracle
    with pytest.raises(ValueError, match="before the outage"):
        wind_hold_trajectory(ref, int(ref.t_ns[0]), int(ref.t_ns[0]) + 100 * NS)


def test_evaluate_json_shape_and_table(tmp_path: Path) -> None:
    n = int(900 * 20)
    ref = _line(wind=np.tile([3.0, 1.0, 0.0], (n, 1)))
    t_s = (ref.t_ns - T0) / NS
    drift = np.where(t_s >= 300, np.minimum(t_s - 300, 300), 0.0)
    sols = {
        "vdm": _shifted(ref, "vdm", np.stack([0.1 * drift, 0 * t_s, 0 * t_s], axis=1)),
        "ins": _shifted(ref, "ins", np.stack([drift, 0 * t_s, 0 * t_s], axis=1)),
    }
    res = evaluate("flight.mcap", ref, sols, [(300.0, 300.0)], T0)
    json.dumps(res)
    o = res["outages"][0]
    assert set(o) == {"start_s", "duration_s", "methods"}
    assert set(o["methods"]) == {"vdm", "ins", "wind_floor", "wind_hold"}
    assert set(o["methods"]["vdm"]) == {
        "rms_h_m",
        "max_h_m",
        "end_h_m",
        "rms_v_m",
        "reconverge_s",
        "diverged",
        "nees_pos_h",
        "nees_vel_h",
    }
    assert o["methods"]["ins"]["rms_h_m"] > 9 * o["methods"]["vdm"]["rms_h_m"]
    table = markdown_table(res)
    assert "inertial coasting" in table and "wind floor" in table


def test_solution_file_round_trip_and_plots(tmp_path: Path) -> None:
    ref = _line(400.0, rate=10.0, wind=np.tile([2.0, 0.0, 0.0], (4000, 1)))
    sol = Solution({"flight": "x", "outages": [[100.0, 120.0]], "coef_names": ["C_a", "C_b"]})
    n = len(ref.t_ns)
    sol.add(
        "vdm",
        t_ns=ref.t_ns,
        lla=ref.lla,
        n_state=np.where(np.arange(n) < n // 2, 47, 26),
        step_ms=np.full(n, 0.3),
        wind_n=np.tile([1.9, 0.1, 0.0], (n, 1)),
        wind_sigma=np.full((n, 3), 0.5),
        coef=np.ones((n, 2)),
        coef_sigma=np.full((n, 2), 0.1),
        # an IMU-innovation flag for 10 s, coasting in the outage, one health reset at 150 s
        health=np.where((ref.t_ns >= T0 + 140 * NS) & (ref.t_ns < T0 + 150 * NS),
                        FLAGS["imu_innovation"], 0),
        mode=((ref.t_ns >= T0 + 100 * NS) & (ref.t_ns < T0 + 220 * NS)).astype(np.int64)
        + 2 * (ref.t_ns >= T0 + 150 * NS),
        # IMU NIS every epoch (above its gate of 22.5 in the last 50 s), baro every 10th
        nis=np.column_stack([np.where(ref.t_ns > T0 + 350 * NS, 40.0, 3.0),
                             np.where(np.arange(n) % 10 == 0, 0.5, np.nan)]),
    )  # fmt: skip
    sol.meta["nis_streams"], sol.meta["nis_gates"] = ["imu", "baro"], {"imu": 22.5, "baro": 15.1}
    path = tmp_path / "sol.npz"
    sol.save(path)
    back = load_solution(path)
    assert back.meta["methods"] == ["vdm"]
    assert np.array_equal(back.methods["vdm"]["t_ns"], ref.t_ns)
    files = write_plots(back, ref, [(100.0, 120.0)], T0, tmp_path / "plots")
    names = {f.name for f in files}
    assert {
        "outage1_trajectory.png",
        "horizontal_error.png",
        "state_timing.png",
        "wind.png",
        "coefficients.png",
        "health.png",
        "innovations.png",
    } <= names
    assert all(f.stat().st_size > 5000 for f in files)


def test_bad_solution_files(tmp_path: Path) -> None:
    with pytest.raises(SolutionError, match="cannot read"):
        load_solution(tmp_path / "missing.npz")
    sol = Solution({})
    with pytest.raises(SolutionError, match="missing 'lla'"):
        sol.add("vdm", t_ns=np.arange(3))
    with pytest.raises(SolutionError, match="rows"):
        sol.add("vdm", t_ns=np.arange(3), lla=np.zeros((2, 3)))


def test_outage_is_half_open_and_nees_of_an_honest_and_an_overconfident_sigma() -> None:
    # Given a solution whose error jumps to 100 m exactly at the outage end (the first returning
    # fix), and 3 m North / 4 m East inside, with a 1-sigma of 3/4 m (honest) or 0.3/0.4 m
    ref = _line(200.0)
    t_a, t_b = T0 + 50 * NS, T0 + 100 * NS
    t = ref.t_ns
    off = np.zeros((len(t), 3))
    off[(t >= t_a) & (t < t_b)] = [3.0, 4.0, 0.0]
    off[t == t_b] = [100.0, 0.0, 0.0]
    sol = _shifted(ref, "vdm", off)
    for scale, want in ((1.0, 1.0), (0.1, 100.0)):
        sig = np.tile([3.0 * scale, 4.0 * scale, 1.0], (len(t), 1))
        s2 = Trajectory("vdm", sol.t_ns, sol.lla, ref.v_n, sigma_pos=sig, sigma_vel=sig)
        m = outage_metrics(s2, ref, t_a, t_b)
        # Then the end error is the last withheld sample's (5 m), not the returning fix's
        assert m.end_h_m == pytest.approx(5.0, abs=1e-3)
        assert m.max_h_m == pytest.approx(5.0, abs=1e-3)
        # And the NEES per dof is 1 for the honest sigma, 100 for the overconfident one
        assert m.nees_pos_h == pytest.approx(want, rel=1e-3)
        assert not m.diverged


def test_a_diverged_solution_has_no_reconvergence_time() -> None:
    ref = _line(200.0)
    t_a, t_b = T0 + 50 * NS, T0 + 100 * NS
    off = np.zeros((len(ref.t_ns), 3))
    off[(ref.t_ns >= t_a) & (ref.t_ns < t_b), 0] = 2.0e4  # 20 km inside the outage
    m = outage_metrics(_shifted(ref, "vdm", off), ref, t_a, t_b)
    assert m.diverged and m.reconverge_s is None
