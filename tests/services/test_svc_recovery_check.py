"""The VDM's recovery check against GiiNav (``services.vdm.recovery_check``), pure logic."""

from __future__ import annotations

import numpy as np

from services.vdm.recovery_check import MAX_AGE_S, GiiNavAgreement
from shared import earth
from shared.messages import NavSolution

LLA0 = np.array([0.82, 0.11, 400.0])
V = (20.0, 5.0, -1.0)
R_POS = np.diag([1.5, 1.5, 3.0]) ** 2


def gii(t_ns: int, lla: np.ndarray = LLA0, sigma: float = 2.0) -> NavSolution:
    return NavSolution(
        t_ns=t_ns, source="giinav", lla=tuple(lla), v_n=V, q_nb=(1.0, 0.0, 0.0, 0.0),
        sigma_pos_ned=(sigma, sigma, 2 * sigma), sigma_vel_n=(0.1, 0.1, 0.2),
        sigma_att=(0.01, 0.01, 0.02), wind_n=(0.0, 0.0, 0.0), n_state=15, mode="giinav",
    )  # fmt: skip


def test_a_fix_giinav_sees_is_allowed_a_spoof_is_not() -> None:
    chk = GiiNavAgreement()
    chk.add(gii(1_000_000_000))
    # Given a fix 0.2 s later where GiiNav's motion puts the antenna (1 m of noise)
    moved = earth.ned_to_lla(np.array(V) * 0.2 + [1.0, -1.0, 0.5], LLA0)
    assert chk("gnss_pos", 1_200_000_000, moved, R_POS)
    # a fix 10 km off, or 60 m off (beyond 5 sigma of GiiNav + fix + floor), is refused
    for off in (10_000.0, 60.0):
        spoof = earth.ned_to_lla(np.array(V) * 0.2 + [off, 0.0, 0.0], LLA0)
        assert not chk("gnss_pos", 1_200_000_000, spoof, R_POS)
    # velocity: GiiNav's within the gate, 5 m/s off is not
    assert chk("gnss_vel", 1_100_000_000, np.array(V) + 0.3, np.eye(3) * 0.04)
    assert not chk("gnss_vel", 1_100_000_000, np.array(V) + [5.0, 0, 0], np.eye(3) * 0.04)
    assert chk.allowed == 2 and chk.refused == {"no_giinav": 0, "disagrees": 3}


def test_a_drifted_giinav_agrees_through_its_covariance_and_staleness_refuses() -> None:
    chk = GiiNavAgreement()
    # Given GiiNav after a long outage: 150 m off with a 60-m sigma, the real fix agrees
    chk.add(gii(0, earth.ned_to_lla(np.array([150.0, 0.0, 0.0]), LLA0), sigma=60.0))
    assert chk("gnss_pos", 0, LLA0, R_POS)
    # no GiiNav solution within MAX_AGE_S of the fix: refused, counted apart
    assert not chk("gnss_pos", round((MAX_AGE_S + 0.1) * 1e9), LLA0, R_POS)
    assert not GiiNavAgreement()("gnss_pos", 0, LLA0, R_POS)
    assert chk.refused["no_giinav"] == 1
    # an out-of-order GiiNav solution is ignored; other streams are never force-fused
    chk.add(gii(-5))
    assert len(chk.solutions) == 1
    assert not chk("baro", 0, np.array([400.0]), np.eye(1))
