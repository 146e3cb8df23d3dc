"""Scenario tests of the VDM filter on a short synthetic TP2 flight (the VDM itself as truth)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from shared import earth, keys
from shared.messages import Message
from shared.rotations import quat_conj, quat_log, quat_mult
from vdm_estimator import navigate
from vdm_estimator.bench import TruthInit
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.navigate import run_navigation
from vdm_estimator.platforms import load_platform

from .test_robustness import tuned_config

NAMES = {keys.IMU: "imu", keys.GNSS_POS: "gnss_pos", keys.GNSS_VEL: "gnss_vel"}
S = 10**9
COV: dict[int, np.ndarray] = {}  # pos/vel/att covariance of the latest run, per epoch


@pytest.fixture(scope="module")
def flight() -> SyntheticFlight:
    pl = load_platform(load_platform_config("tp2"))
    return simulate(pl, 100.0, seed=3, settle_s=15.0)


def run_vdm(
    fl: SyntheticFlight,
    delay_ns: Callable[[str, int], int] = lambda s, t: 0,
    reduce_after_s: float = -1.0,
    t_end_s: float = 60.0,
    gnss_wait_s: float | None = None,
    platform: str = "tp2",
) -> tuple[ResourceManager, dict[int, np.ndarray]]:
    """Start from the (perturbed) truth, deliver messages at t + delay, record x per epoch."""
    cfg = load_platform_config(platform)
    pl = load_platform(cfg)
    init = TruthInit(pl, fl, 0)
    rng = np.random.default_rng(5)
    d_ned = rng.normal(0, 1.0, 3)
    init.lla = earth.ned_to_lla(d_ned, init.lla)
    init.v_n = init.v_n + rng.normal(0, 0.1, 3)
    rm = build_vdm(cfg, init, fl.u[0], reduce_after_s=reduce_after_s)
    if gnss_wait_s is not None:  # shorter than the delays: forces back-propagation
        for name in ("gnss_pos", "gnss_vel"):
            rm.streams[name].timer.wait_ns = round(gnss_wait_s * S)
    sol: dict[int, np.ndarray] = {}

    def rec(k: int, m: ResourceManager, replay: bool) -> None:
        sol[k] = m.ekf.x[:10].copy()
        COV[k] = m.ekf.P[:9, :9].copy()

    rm.on_epoch = rec
    t_end = int(fl.t_ns[0]) + round(t_end_s * S)
    msgs: list[tuple[int, str, int, Message]] = [
        (t + delay_ns(s, t), s, t, m) for s, t, m in fl.messages if init.t_ns < t <= t_end
    ]
    msgs.sort(key=lambda a: a[0])
    for now, s, t, m in msgs:
        if s == keys.CC:
            rm.push_command(t, np.array(m.u))  # type: ignore[attr-defined]
        elif s in NAMES:
            z, R = rm.streams[NAMES[s]].sensor.measurement(m)
            rm.push_measurement(NAMES[s], t, z, R)
        rm.step(now)
    rm.step(t_end + S)
    return rm, sol


def errors(fl: SyntheticFlight, rm: ResourceManager, sol: dict[int, np.ndarray]) -> np.ndarray:
    """(K, 9) NED position, velocity and attitude errors at the recorded epochs."""
    out = []
    for k in sorted(sol):
        t = rm.t0_ns + k * rm.period_ns
        i = int(np.searchsorted(fl.t_ns, t))
        if i >= len(fl.t_ns) or fl.t_ns[i] != t:
            continue
        x, xt = sol[k], fl.x[i]
        dp = earth.lla_to_ned(x[:3], xt[:3])
        dth = quat_log(quat_mult(quat_conj(xt[6:10]), x[6:10]))
        out.append(np.concatenate([dp, x[3:6] - xt[3:6], dth]))
    return np.array(out)


def test_late_and_out_of_order_gnss_and_commands_same_trajectory(flight: SyntheticFlight) -> None:
    # Given the same flight fused on time, and with GNSS and commands 100-300 ms late, shuffled
    rng = np.random.default_rng(11)
    lag = {t: int(rng.uniform(0.1, 0.3) * S) for _, t, _ in flight.messages}

    def late(s: str, t: int) -> int:
        return lag[t] if s in (keys.GNSS_POS, keys.GNSS_VEL, keys.CC) else 0

    # When both run
    a, sa = run_vdm(flight, t_end_s=15.0)
    b, sb = run_vdm(flight, late, t_end_s=15.0, gnss_wait_s=0.05)
    # Then the late run back-propagated and both trajectories agree within 1 m
    st = b.stats()
    assert b.n_rollbacks > 50 and st["gnss_pos"].late > 50 and st["cc"].late > 500
    assert st["cc"].out_of_order > 50  # 100 Hz commands with 100-300 ms random lags
    assert b.stats()["gnss_pos"].accepted == a.stats()["gnss_pos"].accepted
    common = sorted(set(sa) & set(sb))
    assert len(common) > 1400
    d = max(float(np.linalg.norm(earth.lla_to_ned(sa[k][:3], sb[k][:3]))) for k in common)
    assert d < 1.0


def test_nees_consistent_with_gnss(flight: SyntheticFlight) -> None:
    # Given a filter fusing IMU and GNSS from a perturbed start
    rm, sol = run_vdm(flight, t_end_s=40.0)
    # When the position/velocity/attitude errors are normalised by the filter's covariance
    e = errors(flight, rm, sol)
    ks = [k for k in sorted(sol) if rm.t0_ns + k * rm.period_ns in set(flight.t_ns.tolist())]
    nees = np.array([e[i] @ np.linalg.solve(COV[k], e[i]) for i, k in enumerate(ks)])
    # Then, after 10 s of convergence, the mean NEES per degree of freedom is near 1
    mean_per_dof = float(np.mean(nees[1000:])) / 9.0
    assert 0.1 < mean_per_dof < 3.0, mean_per_dof


def test_outage_drift_far_below_inertial_coasting(flight: SyntheticFlight, tmp_path: Path) -> None:
    # Given GiiNav and the VDM filter (handed over at ~43 s) on the same flight, GNSS withheld
    # for 25 s from 70 s (a short stand-in for the paper's 5 min after 10 min); the flight is in
    # still air with a constant wind, so the filter is tuned for it (random-walk wind, no gusts)
    cfg = tuned_config(tmp_path, {"wind_model": {"horizontal_tau_s": 0.0}})
    t0 = int(flight.t_ns[0])
    outage = (t0 + 70 * S, t0 + 95 * S)
    sol = run_navigation(flight.messages, cfg, [outage], reduce_after_s=-1.0)
    assert len(sol["t_ns"]) > 1000, "VDM never started"

    def horiz(t_ns: np.ndarray, lla: np.ndarray) -> np.ndarray:
        m = (t_ns >= outage[0]) & (t_ns < outage[1])
        idx = np.searchsorted(flight.t_ns, t_ns[m])
        return np.array([np.linalg.norm(earth.lla_to_ned(p, flight.x[i, :3])[:2])
                         for p, i in zip(lla[m], idx, strict=True)])  # fmt: skip

    vdm = horiz(sol["t_ns"], sol["lla"])
    ins = horiz(sol["giinav_t_ns"], sol["giinav_lla"])
    # Then the VDM's worst horizontal error is far below coasting's
    assert vdm.max() < 0.35 * ins.max(), (vdm.max(), ins.max())


def test_reduction_no_jump_and_rms_within_10_percent(flight: SyntheticFlight) -> None:
    # Given a full filter and one switching to the reduced state after 20 s
    a, sa = run_vdm(flight, t_end_s=50.0)
    b, sb = run_vdm(flight, reduce_after_s=20.0, t_end_s=50.0)
    assert len(b.switch_log) == 1 and b.ekf.platform.n_x == 29
    k_sw = b.switch_log[0][0]
    # Then there is no jump at the switch
    step = np.linalg.norm(earth.lla_to_ned(sb[k_sw + 1][:3], sb[k_sw][:3]))
    assert step < 0.5
    # and the RMS error after it is within 10 % of the full filter's
    ea, eb = errors(flight, a, sa), errors(flight, b, sb)
    n = len(ea) - (len(ea) - 3000)

    def rms(e: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum(e[n:, :3] ** 2, axis=1))))

    assert rms(eb) <= 1.1 * rms(ea) + 0.05, (rms(eb), rms(ea))


def test_delta_wing_runs_and_tracks_truth() -> None:
    # Given a short delta-wing flight (39-state layout: nothing in the filter assumes 47)
    pl = load_platform(load_platform_config("concordes"))
    fl = simulate(pl, 8.0, seed=2, settle_s=0.0)
    # When the VDM filter fuses it
    rm, sol = run_vdm(fl, t_end_s=8.0, platform="concordes")
    # Then it ran every epoch in its own layout and stays within a few metres of the truth
    assert rm.ekf.platform.n_x == pl.n_x != 47 and len(sol) >= 790
    e = errors(fl, rm, sol)
    assert np.all(np.isfinite(e)) and np.abs(e[:, :3]).max() < 5.0
    assert rm.stats()["gnss_pos"].accepted >= 35


def test_navigate_cli_writes_solution(flight: SyntheticFlight, tmp_path: Path) -> None:
    # Given a flight log of the synthetic flight with one outage declared
    from shared.flightlog import FlightInfo, FlightLogWriter

    t0 = int(flight.t_ns[0])
    path = tmp_path / "flight.mcap"
    info = FlightInfo("synthetic", "tp2", t0, 100.0, ((60.0, 10.0),))
    with FlightLogWriter(path, info) as w:
        for s, t, m in flight.messages:
            w.write(s, m, t)
    # When `vdmnav navigate` runs over it
    p = argparse.ArgumentParser()
    navigate.add_parser(p.add_subparsers())
    out = tmp_path / "sol.npz"
    args = p.parse_args(["navigate", str(path), "--config", "tp2", "-o", str(out)])
    assert args.func(args) == 0
    # Then the solution file holds the VDM, coasting and dead-reckoning solutions and the outage
    from vdm_estimator.solution import load_solution

    sol = load_solution(out)
    assert set(sol.methods) == {"vdm", "ins", "dead_reckoning"}
    vdm = sol.methods["vdm"]
    assert vdm["t_ns"].size > 1000 and np.all(np.isfinite(vdm["lla"]))
    assert set(vdm["n_state"].tolist()) == {50}
    assert vdm["coef"].shape[1] == 21 and np.all(np.isfinite(vdm["wind_n"]))
    assert sol.meta["outages"] == [[60.0, 10.0]]
    assert sol.methods["ins"]["lla"].shape[0] > 100


def test_reduce_on_command(flight: SyntheticFlight) -> None:
    from vdm_estimator.core.vdm import reduce_now

    rm, _ = run_vdm(flight, t_end_s=2.0, reduce_after_s=100.0)
    x_before = rm.ekf.x[:10].copy()
    assert reduce_now(rm) and rm.ekf.platform.n_x == 29
    assert np.array_equal(rm.ekf.x[:10], x_before)
    assert not reduce_now(rm)
    assert rm.history.n_dx == 28
