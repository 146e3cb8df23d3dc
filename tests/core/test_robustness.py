"""Regression tests of the divergence fixes: GNSS rejection recovery and the non-finite guard."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from shared import earth, keys
from shared.messages import GnssPos
from vdm_estimator.bench import TruthInit
from vdm_estimator.config import PlatformConfig, load_platform_config
from vdm_estimator.core.manager import RecoveryCheck, ResourceManager
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.platforms import load_platform

NAMES = {keys.IMU: "imu", keys.GNSS_POS: "gnss_pos", keys.GNSS_VEL: "gnss_vel"}
S = 10**9


def tuned_config(tmp_path: Path, filter_keys: dict[str, dict[str, float]]) -> PlatformConfig:
    """tp2 with extra ``filter.<section>.<key>`` leaves (``vdm_estimator/tuning.py``)."""
    doc = yaml.safe_load((Path(load_platform_config("tp2").path)).read_text())
    for section, leaves in filter_keys.items():
        node = doc["filter"].setdefault(section, {})
        for k, v in leaves.items():
            unit = node.get(k, {}).get("unit", "s")  # the callers override times [s]
            node[k] = {"value": v, "unit": unit, "description": "test override"}
    p = tmp_path / f"tp2_{abs(hash(str(filter_keys)))}.yaml"
    p.write_text(yaml.safe_dump(doc))
    return load_platform_config(str(p))


@pytest.fixture(scope="module")
def flight() -> SyntheticFlight:
    return simulate(load_platform(load_platform_config("tp2")), 60.0, seed=4, settle_s=10.0)


def run(fl: SyntheticFlight, cfg: PlatformConfig, jump_at_s: float, jump_m: float,
        poison_at_s: float | None = None, allow: RecoveryCheck | None = None,
        ) -> ResourceManager:  # fmt: skip
    """Fuse the flight; GNSS positions after ``jump_at_s`` are moved ``jump_m`` North."""
    init = TruthInit(load_platform(cfg), fl, 0)
    rm = build_vdm(cfg, init, fl.u[0], reduce_after_s=-1.0)
    rm.allow_recovery = allow
    t_jump = int(fl.t_ns[0]) + round(jump_at_s * S)
    poisoned = poison_at_s is None
    for s, t, m in fl.messages:
        if t <= init.t_ns:
            continue
        if s == keys.CC:
            rm.push_command(t, np.array(m.u))  # type: ignore[attr-defined]
        elif s in NAMES:
            if isinstance(m, GnssPos) and t >= t_jump:
                lla = earth.ned_to_lla(np.array([jump_m, 0.0, 0.0]), np.array(m.lla))
                m = dataclasses.replace(m, lla=tuple(lla))
            z, R = rm.streams[NAMES[s]].sensor.measurement(m)
            rm.push_measurement(NAMES[s], t, z, R)
        rm.step(t)
        if not poisoned and t >= int(fl.t_ns[0]) + round(poison_at_s * S):  # type: ignore[operator]
            rm.ekf.x[3] = np.nan  # e.g. a numerical blow-up inside the model
            poisoned = True
    return rm


def north_offset(fl: SyntheticFlight, rm: ResourceManager) -> float:
    i = int(np.searchsorted(fl.t_ns, rm.t_ns))
    return float(earth.lla_to_ned(rm.ekf.x[:3], fl.x[min(i, len(fl.t_ns) - 1), :3])[0])


def test_recovery_follows_a_gnss_position_jump(flight: SyntheticFlight, tmp_path: Path) -> None:
    # Given GNSS positions that jump 80 m North after 30 s (e.g. the first fix after a long
    # outage the filter has drifted through), with and without the recovery policy
    on = run(flight, tuned_config(tmp_path, {"recovery": {"after_s": 5.0}}), 30.0, 80.0)
    off = run(flight, tuned_config(tmp_path, {"recovery": {"after_s": 0.0}}), 30.0, 80.0)
    st_on, st_off = on.stats()["gnss_pos"], off.stats()["gnss_pos"]
    # Then without recovery the gate rejects every later fix and the filter never follows
    assert st_off.recovered == 0 and st_off.rejected > 100
    assert abs(north_offset(flight, off)) < 20.0
    # And with it the position is reset once, after which the fixes are accepted again
    assert 1 <= st_on.recovered <= 3, st_on
    assert st_on.rejected < 40, st_on
    assert abs(north_offset(flight, on) - 80.0) < 5.0


def test_recovery_refused_by_the_owners_check_is_not_a_spoofing_door(
    flight: SyntheticFlight, tmp_path: Path
) -> None:
    # Given the same jump (now a spoofed GNSS 10 km off) and a recovery check that disagrees
    # (the conventional filter sees no such motion)
    asked: list[tuple[str, int]] = []

    def disagree(name: str, t_ns: int, z: np.ndarray, R: np.ndarray) -> bool:
        asked.append((name, t_ns))
        return False

    cfg = tuned_config(tmp_path, {"recovery": {"after_s": 5.0}})
    rm = run(flight, cfg, 30.0, 10_000.0, allow=disagree)
    st = rm.stats()["gnss_pos"]
    # Then nothing is force-fused, every refusal is counted, the filter stays on the truth
    assert st.recovered == 0 and st.rejected > 100, st
    assert rm.n_recovery_refused >= 100 and {n for n, _ in asked} == {"gnss_pos"}
    assert abs(north_offset(flight, rm)) < 20.0


def test_non_finite_state_is_reset_not_raised(flight: SyntheticFlight) -> None:
    # Given a filter whose state turns NaN mid-flight
    rm = run(flight, load_platform_config("tp2"), 1e9, 0.0, poison_at_s=25.0)
    # Then it was reset (counted) from the last finite state and kept navigating near the truth
    assert rm.ekf.n_resets == 1
    assert np.isfinite(rm.ekf.x).all() and np.isfinite(rm.ekf.P).all()
    assert abs(north_offset(flight, rm)) < 5.0
