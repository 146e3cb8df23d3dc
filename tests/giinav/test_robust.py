"""GiiNav after bad input: an IMU gap and an absurd sample re-align it in the air (counted), it
never produces a non-finite solution, and it navigates again afterwards."""

from __future__ import annotations

import numpy as np
import pytest

from shared import earth
from vdm_estimator.giinav import GiiNav, GiiNavConfig
from vdm_estimator.giinav.navigator import GUARD, IMU_GAP
from vdm_estimator.giinav.testing import Truth

from .helpers import LEVER


def _feed(nav: GiiNav, truth: Truth, k0: int, k1: int) -> None:
    gi = {int(g): j for j, g in enumerate(truth.gnss_idx)}
    for k in range(k0, k1):
        t = int(truth.t_ns[k + 1])
        nav.process_imu(t, truth.f_b[k], truth.omega_b[k])
        j = gi.get(k + 1)
        if j is not None:
            nav.process_gnss_pos(t, truth.gnss_lla[j], np.full(3, 0.5))
            nav.process_gnss_vel(t, truth.gnss_v_n[j], 0.05)


def _h_error(nav: GiiNav, truth: Truth, k: int) -> float:
    s = nav.solution()
    d = earth.lla_to_ned(s.lla, truth.lla[k])
    return float(np.hypot(d[0], d[1]))


@pytest.fixture()
def aligned(truth_wind: Truth) -> GiiNav:
    nav = GiiNav(GiiNavConfig(lever_gnss=tuple(LEVER)))
    _feed(nav, truth_wind, 0, 12_000)  # 120 s at 100 Hz
    assert nav.aligned
    return nav


def test_imu_gap_realigns_in_the_air(aligned: GiiNav, truth_wind: Truth) -> None:
    # Given an aligned navigator, When the IMU (and GNSS) stops for 4 s
    nav = aligned
    _feed(nav, truth_wind, 12_400, 24_000)
    # Then it re-aligned once (before: every later IMU sample refused, "not in (0, 1)")
    assert nav.resets[IMU_GAP] == 1 and nav.resets[GUARD] == 0
    assert nav.aligned
    assert _h_error(nav, truth_wind, 24_000) < 5.0


def test_absurd_imu_value_resets_and_never_goes_nan(aligned: GiiNav, truth_wind: Truth) -> None:
    # Given an aligned navigator, When one finite absurd IMU sample arrives (1e300 m/s^2)
    nav = aligned
    t = int(truth_wind.t_ns[12_001])
    nav.process_imu(t, np.array([1e300, 0.0, 0.0]), truth_wind.omega_b[12_000])
    _feed(nav, truth_wind, 12_001, 24_000)
    # Then the guard re-aligned it (counted), every solution is finite, and it navigates again
    assert nav.resets[GUARD] == 1
    s = nav.solution()
    assert np.all(np.isfinite(s.lla)) and np.all(np.isfinite(s.covariance))
    assert nav.aligned and _h_error(nav, truth_wind, 24_000) < 5.0


def test_batch_imu_with_a_gap_realigns(truth_wind: Truth) -> None:
    nav = GiiNav(GiiNavConfig(lever_gnss=tuple(LEVER)))
    _feed(nav, truth_wind, 0, 12_000)
    k = np.r_[12_400:12_500]  # 4 s gap, then a batch of 1 s
    nav.process_imu_batch(truth_wind.t_ns[k + 1], truth_wind.f_b[k], truth_wind.omega_b[k])
    assert nav.resets[IMU_GAP] == 1 and not nav.aligned  # aligning again


def test_gnss_sigma_must_be_positive(aligned: GiiNav) -> None:
    with pytest.raises(ValueError, match="sigma"):
        aligned.process_gnss_pos(aligned._t_ns, np.array([0.8, 0.1, 100.0]), np.zeros(3))
    with pytest.raises(ValueError, match="sigma"):
        aligned.process_gnss_vel(aligned._t_ns, np.zeros(3), 0.0)
