"""Integrity monitor (core/health.py) and the health reset of the offline runner.

Unit checks of each flag on crafted states, then the issue's end-to-end demand: a filter fed
deliberately wrong coefficients (signs flipped, 10x off) and a wrong elevator sign, or a pitot
with a 3 m/s bias, never publishes a non-finite position nor one beyond 10 km + 50 m/s x the time
since the last fix; the wrong model is flagged and reset from GiiNav, the biased pitot flagged
(advisory: no reset), a true pitot not. The pitot check itself: tests/core/test_pitot_check.py.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from shared import earth, keys
from shared.flightlog import read_flight
from shared.messages import Airspeed
from vdm_estimator.config import PlatformConfig, load_platform_config
from vdm_estimator.core import health as hm
from vdm_estimator.navigate import run_navigation
from vdm_estimator.outages import outage_windows_ns
from vdm_estimator.platforms import load_platform
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

NS = 1_000_000_000


def _state(V: float = 25.0, alpha: float = 0.05, omega: float = 0.1) -> tuple[object, np.ndarray]:
    pl = load_platform(load_platform_config("tp2"), reduced=False)
    L = pl.layout
    x = np.zeros(pl.n_x)
    x[L.sx("pos")] = [0.8, 0.1, 500.0]
    x[L.sx("quat")] = [1.0, 0.0, 0.0, 0.0]
    x[L.sx("vel")] = [V * math.cos(alpha), 0.0, V * math.sin(alpha)]
    x[L.sx("omega")] = [omega, 0.0, 0.0]
    prior = {c.name: c.value for c in pl.cfg.coefficients}
    x[L.sx("coef")] = [prior[n] for n in pl.model.coef_names]
    return pl, x


def test_plausible_state_is_healthy_and_each_check_flags() -> None:
    # Given a level flight state at 25 m/s with the a-priori coefficients
    pl, x = _state()
    mon = hm.HealthMonitor(hm.HealthLimits(every=1), pl)
    # Then it is healthy
    assert mon.check(0, x, False).flags == 0
    # And each implausibility raises its own flag
    for bad, flag in (
        (_state(V=120.0)[1], hm.AIRSPEED),
        (_state(alpha=0.9)[1], hm.AIR_ANGLES),
        (_state(omega=9.0)[1], hm.BODY_RATE),
    ):
        mon = hm.HealthMonitor(hm.HealthLimits(every=1), pl)
        assert mon.check(0, bad, False).flags & flag
    x2 = x.copy()
    c = pl.layout.sx("coef")
    x2[c.start] += 50 * max(c_.sigma for c_ in pl.cfg.coefficients)
    mon = hm.HealthMonitor(hm.HealthLimits(every=1, reset_after_s=0.0), pl)
    st = mon.check(0, x2, False)
    assert st.flags & hm.COEFFICIENTS and not st.reset_requested  # advisory only
    # A fired numerical guard asks for a reset at once
    st = hm.HealthMonitor(hm.HealthLimits(), pl).check(0, x, True)
    assert st.flags & hm.NUMERIC and st.reset_requested


def test_reset_after_persistent_flags_and_position_bound() -> None:
    pl, x = _state(V=120.0)
    mon = hm.HealthMonitor(hm.HealthLimits(every=1, reset_after_s=1.0), pl)
    # A persistent implausibility requests a reset only after reset_after_s
    assert not mon.check(0, x, False).reset_requested
    assert not mon.check(NS // 2, x, False).reset_requested
    assert mon.check(NS, x, False).reset_requested
    # The position bound: 10 km + 50 m/s since the last fix, immediate
    pl, x = _state()
    mon = hm.HealthMonitor(hm.HealthLimits(every=1), pl)
    mon.on_fix(0, x[pl.layout.sx("pos")].copy())
    far = x.copy()
    far[pl.layout.sx("pos").start] += 10_500.0 / 6.37e6  # ~10.5 km North
    assert mon.check(0, far, False).flags & hm.POSITION_BOUND
    assert mon.check(0, far, False).reset_requested
    assert not mon.check(20 * NS, far, False).flags & hm.POSITION_BOUND  # 11 km allowed


def test_imu_innovation_window_and_snapshot_roundtrip() -> None:
    pl, x = _state()
    mon = hm.HealthMonitor(hm.HealthLimits(window_s=1.0), pl)
    for k in range(300):  # 3 s of IMU samples gated out with a huge NIS
        mon.on_update("imu", k * NS // 100, False, 600.0, 6)
    snap = mon.snapshot()
    assert mon.check(3 * NS, x, False).flags & hm.IMU_INNOVATION
    # restoring a snapshot restores the decision exactly (back-propagation)
    other = hm.HealthMonitor(hm.HealthLimits(window_s=1.0), pl)
    other.restore(snap)
    assert other.check(3 * NS, x, False).flags == mon.status.flags
    # a healthy stream clears it
    for k in range(300, 800):
        mon.on_update("imu", k * NS // 100, True, 1.0, 6)
    assert not mon.check(8 * NS, x, False).flags & hm.IMU_INNOVATION


def test_a_pitot_scale_error_raises_the_advisory_flag() -> None:
    # Given 10 min of circles at 25 m/s in a 6 m/s wind, a pitot reading 12 % high
    pl, x = _state()
    mon = hm.HealthMonitor(hm.HealthLimits(every=1, reset_after_s=0.0), pl)
    rng = np.random.default_rng(3)
    R = np.array([[0.25]])
    for i in range(6000):
        t_ns = i * NS // 10
        psi = 2.0 * math.pi * i / 600.0
        v = 25.0 * np.array([math.cos(psi), math.sin(psi), 0.0]) + [4.0, -4.5, 0.0]
        mon.admit("gnss_vel", t_ns, v, np.eye(3))
        mon.admit("airspeed", t_ns + NS // 100, np.array([1.12 * 25.0 + rng.normal()]), R)
    # Then the flag is raised, advisory: no reset
    st = mon.check(600 * NS, x, False)
    assert st.flags & hm.PITOT_SCALE and not st.reset_requested
    assert abs(mon.pitot.scale - 0.12) < 0.02
    # and it is part of the rolled-back state
    other = hm.HealthMonitor(hm.HealthLimits(every=1), pl)
    other.restore(mon.snapshot())
    assert other.check(600 * NS, x, False).flags & hm.PITOT_SCALE


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("health") / "short.mcap"
    write_flight(simulate("short", SimSettings(seed=5)), path)
    return path


@pytest.fixture(scope="module")
def long_flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The short flight flown on to 180 s: the pitot check needs minutes to tell a 3 m/s bias
    from the wind (its flag is first raised at 160 s, 95 s of GNSS velocity after the outage)."""
    path = tmp_path_factory.mktemp("health") / "short180.mcap"
    write_flight(simulate("short", SimSettings(seed=5, duration_s=180.0)), path)
    return path


def _wrong_coefficients(cfg: PlatformConfig) -> PlatformConfig:
    coefs = tuple(dataclasses.replace(c, value=-10.0 * c.value, sign=0) for c in cfg.coefficients)
    acts = tuple(
        dataclasses.replace(a, gain=-a.gain) if a.name == "de" else a for a in cfg.actuators
    )
    return dataclasses.replace(cfg, coefficients=coefs, actuators=acts)


def _with_pitot(cfg: PlatformConfig) -> PlatformConfig:
    sensors = dict(cfg.sensors)
    sensors["airspeed"] = dataclasses.replace(sensors["airspeed"], enabled=True)
    return dataclasses.replace(cfg, sensors=sensors)


def _biased_pitot(messages, bias: float):  # type: ignore[no-untyped-def]
    for suffix, t, msg in messages:
        if suffix == keys.AIRSPEED and isinstance(msg, Airspeed):
            msg = dataclasses.replace(msg, tas_mps=msg.tas_mps + bias)
        yield suffix, t, msg


@pytest.mark.parametrize("case", ["wrong_model", "biased_pitot", "true_pitot"])
def test_wrong_model_stays_bounded_and_is_flagged(flight: Path, long_flight: Path,
                                                  case: str) -> None:  # fmt: skip
    # Given the short flight with a 20-s outage and a deliberately wrong filter
    log = read_flight(flight if case == "wrong_model" else long_flight)
    cfg = load_platform_config("tp2")
    msgs = log.messages()
    if case == "wrong_model":
        cfg = _wrong_coefficients(cfg)
    else:
        cfg = _with_pitot(cfg)
        msgs = _biased_pitot(msgs, 3.0 if case == "biased_pitot" else 0.0)
    outages = outage_windows_ns(log.info.t0_ns, [(45.0, 20.0)])
    # When it navigates
    raw = run_navigation(msgs, cfg, outages)
    # Then every published position is finite and within the bound of the last fix
    lla, t = raw["lla"], raw["t_ns"]
    assert len(t) > 1000 and np.isfinite(lla).all()
    fixes = [(m.t_ns, np.array(m.lla)) for s, _, m in log.messages([keys.GNSS_POS])]
    ft = np.array([f[0] for f in fixes])
    out = (t >= outages[0][0]) & (t < outages[0][1])
    for k in np.nonzero(out)[0][::50]:
        i = np.searchsorted(ft, outages[0][0]) - 1
        d = earth.lla_to_ned(lla[k], fixes[i][1])
        assert math.hypot(d[0], d[1]) < 10_000.0 + 50.0 * (t[k] - ft[i]) / NS
    # And the wrong model was noticed (flags raised; the wrong dynamics reset from GiiNav)
    if case == "wrong_model":
        flagged = np.count_nonzero(raw["health"]) + len(raw["health_resets"])
        assert len(raw["health_resets"]) >= 1 and flagged > 0
        return
    # A 3 m/s pitot bias (13 %) is flagged by the pitot check, a true pitot never; neither
    # resets anything (the flag is advisory). The VDM fuses the pitot only once the check has
    # validated it: the biased one never, the true one from about two minutes on
    pitot = (raw["health"] & hm.PITOT_SCALE) != 0
    st = raw["stats_full"]["airspeed"]
    assert len(raw["health_resets"]) == 0
    if case == "biased_pitot":
        assert pitot.any() and st["withheld"] == st["received"] > 1000
    else:
        assert not pitot.any() and 0 < st["withheld"] < st["received"] - 100
