"""Pitot scale check (core/pitot_check.py) on a crafted flight.

An aircraft flies circles at 22 m/s through a steady 6 m/s wind with Dryden-like gusts (white
noise, 1 m/s) on the pitot; GNSS velocity is exact. The check must learn a scale error it was not
told (10 %, -12 %) to within a couple of per cent and flag it, must not flag a true pitot, must
keep the projection on body x (``set_axial``) apart from a scale error, and must roll back.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vdm_estimator.core.pitot_check import PitotCheck, PitotCheckConfig

NS = 1_000_000_000


def _fly(check: PitotCheck, k_true: float, axial: float = 1.0, seconds: int = 600,
         seed: int = 1) -> None:  # fmt: skip
    rng = np.random.default_rng(seed)
    wind = np.array([4.0, -4.5])
    V = 22.0
    for i in range(seconds * 10):  # 10 Hz
        t = i / 10.0
        psi = 2.0 * math.pi * t / 60.0  # one circle a minute
        air = V * np.array([math.cos(psi), math.sin(psi)])
        v = air + wind
        t_ns = int(t * NS)
        check.on_gnss_velocity(t_ns, np.array([v[0], v[1], 0.0]))
        check.set_axial(axial)
        tas = (1.0 + k_true) * axial * V + rng.normal(0.0, 1.0)
        check.on_airspeed(t_ns + NS // 100, tas, 0.5)


@pytest.mark.parametrize("k_true", [0.10, -0.12])
def test_a_wrong_scale_is_learnt_and_flagged(k_true: float) -> None:
    check = PitotCheck()
    _fly(check, k_true)
    assert abs(check.scale - k_true) < 0.02
    assert check.faulty() and not check.validated()
    assert check.n_updates > 300  # about one a second


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_true_pitot_is_not_flagged_and_is_validated_once_converged(seed: int) -> None:
    check = PitotCheck()
    _fly(check, 0.0, seconds=20, seed=seed)
    assert not check.validated()  # sigma_k still near its prior: not yet
    _fly(check, 0.0, seed=seed)
    assert abs(check.scale) < 0.02 and not check.faulty() and check.validated()


def test_the_angle_of_attack_is_not_a_scale_error() -> None:
    # Given a pitot that reads the body-x share (0.95) of a true airspeed
    told, untold = PitotCheck(), PitotCheck()
    _fly(told, 0.0, axial=0.95)
    # (the second is not told the share: it sees a -5 % scale)
    _fly(untold, -0.05, axial=1.0)
    assert abs(told.scale) < 0.02
    assert abs(untold.scale + 0.05) < 0.02


def test_a_small_error_inside_the_limit_is_not_a_fault() -> None:
    check = PitotCheck(PitotCheckConfig(limit=0.08))
    _fly(check, 0.04)
    assert abs(check.scale - 0.04) < 0.02 and not check.faulty()


def test_restore_returns_to_the_snapshot() -> None:
    check = PitotCheck()
    _fly(check, 0.1, seconds=120)
    snap = check.snapshot()
    x, P = check.x.copy(), check.P.copy()
    _fly(check, -0.1, seconds=60, seed=7)
    check.restore(snap)
    assert np.array_equal(check.x, x) and np.array_equal(check.P, P)


def test_stale_or_absent_gnss_velocity_makes_no_update() -> None:
    check = PitotCheck()
    check.on_airspeed(NS, 22.0, 0.5)  # no GNSS velocity yet
    check.on_gnss_velocity(2 * NS, np.array([22.0, 0.0, 0.0]))
    check.on_airspeed(3 * NS, 22.0, 0.5)  # 1 s old: beyond max_age_s
    check.on_airspeed(3 * NS, math.nan, 0.5)
    assert not check.started and check.n_updates == 0
