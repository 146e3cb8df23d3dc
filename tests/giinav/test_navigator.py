"""GiiNav interface: solution before/after alignment, VDM hand-over rule, GNSS suppression."""

from __future__ import annotations

import numpy as np
import pytest

from vdm_estimator.giinav import GiiNav, GiiNavConfig
from vdm_estimator.giinav.testing import Truth

from .helpers import LEVER


def _feed(nav: GiiNav, truth: Truth, k0: int, k1: int) -> None:
    gi = set(truth.gnss_idx.tolist())
    for k in range(k0, k1):
        nav.process_imu(int(truth.t_ns[k + 1]), truth.f_b[k], truth.omega_b[k])
        if k + 1 in gi:
            j = int(np.searchsorted(truth.gnss_idx, k + 1))
            t = int(truth.t_ns[k + 1])
            nav.process_gnss_pos(t, truth.gnss_lla[j], np.full(3, 0.5))
            nav.process_gnss_vel(t, truth.gnss_v_n[j], 0.05)


def test_solution_before_alignment_is_flagged(truth_wind: Truth) -> None:
    nav = GiiNav(GiiNavConfig(lever_gnss=tuple(LEVER)))
    _feed(nav, truth_wind, 0, 200)
    s = nav.solution()
    assert not s.aligned and not nav.ready_for_vdm()
    assert np.all(np.isinf(np.diag(s.covariance)))
    with pytest.raises(RuntimeError, match="not aligned"):
        nav.initial_state_for_vdm()


def test_vdm_initial_state_after_airborne_hold(truth_wind: Truth) -> None:
    cfg = GiiNavConfig(lever_gnss=tuple(LEVER), airborne_speed=15.0, airborne_hold_s=5.0)
    nav = GiiNav(cfg)
    nav.initialise(
        int(truth_wind.t_ns[0]), truth_wind.lla[0], truth_wind.v_n[0], truth_wind.q_nb[0]
    )
    _feed(nav, truth_wind, 0, 400)
    assert not nav.ready_for_vdm()  # 4 s < 5 s hold
    _feed(nav, truth_wind, 400, 700)
    assert nav.ready_for_vdm()
    init = nav.initial_state_for_vdm()
    assert init.t_ns == int(truth_wind.t_ns[700])
    assert init.covariance.shape == (15, 15)
    assert np.linalg.eigvalsh(init.covariance).min() > 0
    assert np.linalg.norm(init.v_n - truth_wind.v_n[700]) < 0.2
    assert init.wind_n is None
    assert init.omega_b is not None
    assert np.linalg.norm(init.omega_b - truth_wind.omega_b[699]) < 1e-3


def test_gnss_suppression_is_counted_and_coasts(truth_wind: Truth) -> None:
    nav = GiiNav(GiiNavConfig(lever_gnss=tuple(LEVER)))
    nav.initialise(
        int(truth_wind.t_ns[0]), truth_wind.lla[0], truth_wind.v_n[0], truth_wind.q_nb[0]
    )
    nav.set_gnss_enabled(False)
    _feed(nav, truth_wind, 0, 300)
    assert nav.suppressed == 60 and "gnss_pos" not in nav.stats
    sd0 = np.sqrt(nav.solution().covariance[0, 0])
    nav.set_gnss_enabled(True)
    _feed(nav, truth_wind, 300, 400)
    assert nav.stats["gnss_pos"].accepted == 10
    assert np.sqrt(nav.solution().covariance[0, 0]) < sd0


def test_batch_imu_rejects_non_increasing_time(truth_wind: Truth) -> None:
    nav = GiiNav()
    nav.initialise(
        int(truth_wind.t_ns[0]), truth_wind.lla[0], truth_wind.v_n[0], truth_wind.q_nb[0]
    )
    t = truth_wind.t_ns[[2, 1, 3]]
    with pytest.raises(ValueError, match="not increasing"):
        nav.process_imu_batch(t, truth_wind.f_b[0:3], truth_wind.omega_b[0:3])


def test_rejected_gnss_recovers_after_the_timeout(truth_wind: Truth) -> None:
    # Given a navigator whose position is 300 m off with a small covariance (as after a long
    # coast with an optimistic covariance)
    nav = GiiNav(GiiNavConfig(lever_gnss=tuple(LEVER), recovery_s=5.0))
    lla0 = truth_wind.lla[0].copy()
    lla0[0] += 300.0 / 6.37e6
    nav.initialise(int(truth_wind.t_ns[0]), lla0, truth_wind.v_n[0], truth_wind.q_nb[0])
    # When GNSS arrives for 4 s: every position sample is rejected, nothing recovered
    _feed(nav, truth_wind, 0, 400)
    st = nav.stats["gnss_pos"]
    assert st.accepted == 0 and st.rejected > 10 and st.recovered == 0
    # Then after the 5 s timeout the position block is re-opened once and GNSS is fused again
    _feed(nav, truth_wind, 400, 1000)
    assert st.recovered == 1 and st.accepted > 20
    err_n = (nav.solution().lla[0] - truth_wind.lla[1000, 0]) * 6.37e6
    assert abs(err_n) < 5.0
