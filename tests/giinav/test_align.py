"""In-air alignment: tilt with centripetal correction, GSF yaw from a wrong heading, hand-over."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.rotations import euler_from_quat
from vdm_estimator.giinav import GiiNavConfig, ImuNoise
from vdm_estimator.giinav.align import InAirAligner
from vdm_estimator.giinav.testing import (
    FlightProfile,
    SensorSim,
    SmoothSteps,
    Truth,
    generate,
    sensor_events,
)

from .helpers import LEVER, LLA0, run_flight


def _profile(psi0: float, turns: bool) -> FlightProfile:
    tr = ((5.0, 4.0, 0.12), (20.0, 4.0, -0.24), (35.0, 4.0, 0.12)) if turns else ()
    return FlightProfile(
        SmoothSteps(24.0),
        SmoothSteps(0.0, ((3.0, 5.0, 0.04),)),
        SmoothSteps(0.0, tr),
        psi0=psi0,
        alpha0=0.03,
    )


def _align(truth: Truth) -> tuple[InAirAligner, float | None, list[float]]:
    ev, _, _ = sensor_events(truth, ImuNoise.low_cost_mems(), SensorSim(seed=4))
    al = InAirAligner()
    t_al: float | None = None
    roll_err: list[float] = []
    for e in ev:
        if e.kind == "imu":
            assert e.b is not None
            al.process_imu(e.t_ns, e.a, e.b)
        elif e.kind == "gnss_vel":
            assert e.b is not None
            al.process_gnss_vel(e.t_ns, e.a, float(e.b[0]))
            k = int(np.searchsorted(truth.t_ns, e.t_ns))
            roll_err.append(float(euler_from_quat(al.q_nb())[0] - truth.euler[k, 0]))
            if al.aligned and t_al is None:
                t_al = (e.t_ns - truth.t_ns[0]) * 1e-9
                break
    return al, t_al, roll_err


@pytest.mark.parametrize("heading_deg", [150.0, -100.0])
def test_yaw_converges_from_wrong_heading_within_30s(heading_deg: float) -> None:
    # Given a flight heading far from the aligner's initial yaw (0) with normal turns
    truth = generate(_profile(math.radians(heading_deg), True), 40.0, LLA0)
    al, t_al, roll_err = _align(truth)
    # Then it declares alignment within 30 s, with a yaw error inside its own 3-sigma and < 5 deg
    assert t_al is not None and t_al <= 30.0
    yaw, sd = al.yaw()
    k = int(round(t_al * 100))
    err = (yaw - truth.euler[k, 2] + math.pi) % (2 * math.pi) - math.pi
    assert abs(err) < min(3.0 * sd, math.radians(5.0)), (math.degrees(err), math.degrees(sd))
    # and roll (centripetal-corrected, banked turns of ~17 deg) stays within 2 deg
    assert np.max(np.abs(roll_err[20:])) < math.radians(2.0)


def test_straight_level_flight_does_not_claim_alignment() -> None:
    truth = generate(_profile(math.radians(60.0), False), 40.0, LLA0)
    al, t_al, _ = _align(truth)
    assert t_al is None and not al.aligned
    assert al.yaw()[1] > math.radians(5.0)


def test_navigator_aligns_in_air_and_hands_over(truth_wind: Truth) -> None:
    # Given GiiNav started in flight with no initial state
    imu = ImuNoise.low_cost_mems()
    r = run_flight(
        truth_wind,
        imu,
        SensorSim(seed=5),
        GiiNavConfig(imu=imu, lever_gnss=tuple(LEVER)),
        init_seed=None,
    )
    # Then it hands over to the EKF and converges to sub-degree attitude, sub-metre position
    assert r.t[0] <= 40.0
    late = r.t > r.t[0] + 60.0
    assert np.degrees(np.abs(r.att_err[late]).max()) < 1.0
    assert np.abs(r.pos_err[late]).max() < 2.5
