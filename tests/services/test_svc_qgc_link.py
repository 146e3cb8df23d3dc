"""The QGC link in-process against a pymavlink peer posing as QGroundControl, over real UDP.

The link runs on a stepped clock (its rate limits and periods), so what is sent when does not
depend on the machine's speed; the UDP traffic is real and waited for.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh
from svc_helpers import free_port, wait_for
from synth import T0, lla, nav

from services.gcs_bridge.qgc import QgcLink
from services.gcs_bridge.qgc_status import HORIZ_POS, PRED_POS, VALID, estimator_flags
from shared import geoid
from shared.service import Service, ServiceConfig
from shared.zenoh_session import ZenohSettings
from vdm_estimator.core import health as hm

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

SYSID = 42
MAV = mavutil.mavlink


class Clock:
    """A monotonic clock the test steps [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@dataclasses.dataclass
class Rig:
    link: QgcLink
    svc: Service
    peer: Any
    clock: Clock
    got: list[Any]

    def exchange(self, until: Callable[[list[Any]], bool], timeout_s: float = 5.0) -> list[Any]:
        """Poll the link and collect what the peer receives from us until ``until`` holds."""
        self.got.clear()

        def done() -> bool:
            self.link.poll(self.svc)
            while (m := self.peer.recv_match(blocking=False)) is not None:
                if m.get_srcSystem() == SYSID:
                    self.got.append(m)
            return until(self.got)

        wait_for(done, timeout_s, 0.01)
        return list(self.got)

    def of(self, kind: str) -> list[Any]:
        return [m for m in self.got if m.get_type() == kind]


@pytest.fixture()
def rig(session: zenoh.Session, client_settings: ZenohSettings) -> Iterator[Rig]:
    port = free_port()
    peer: Any = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common"
    )
    clock = Clock()
    link = QgcLink(f"udpout:127.0.0.1:{port}", SYSID, rate_hz=10.0, clock=clock)
    svc = Service(session, ServiceConfig(name="gcs_bridge", zenoh=client_settings))
    r = Rig(link, svc, peer, clock, [])
    try:
        # the first heartbeat tells the peer where we are (it answers to that address)
        r.exchange(lambda got: any(m.get_type() == "HEARTBEAT" for m in got))
        yield r
    finally:
        svc.close()
        link.close()
        peer.close()


def kinds(*names: str) -> Callable[[list[Any]], bool]:
    return lambda got: all(any(m.get_type() == n for m in got) for n in names)


def test_attitude_rates_and_altitude_above_home(rig: Rig) -> None:
    rate = (0.1, -0.2, 0.3)
    sol = dataclasses.replace(nav(T0, [0.0, 0.0, -30.0], "vdm"), omega_b=rate)
    rig.link.send_solution(sol)
    rig.exchange(kinds("ATTITUDE", "GLOBAL_POSITION_INT"))
    att, gp = rig.of("ATTITUDE")[0], rig.of("GLOBAL_POSITION_INT")[0]
    assert (att.rollspeed, att.pitchspeed, att.yawspeed) == pytest.approx(rate, abs=1e-6)
    assert gp.relative_alt == 0  # no home yet: no height above it
    assert not rig.of("HOME_POSITION")

    fix = lla([5.0, 0.0, -10.0])  # the first GNSS fix: home, 10 m above the origin
    rig.link.see_fix(fix)
    rig.link.see_fix(lla([0.0, 0.0, -25.0]))  # a later fix does not move home
    rig.clock.t += 0.2
    rig.link.send_solution(sol)
    got = rig.exchange(kinds("GLOBAL_POSITION_INT", "HOME_POSITION"))
    gp, home = rig.of("GLOBAL_POSITION_INT")[0], rig.of("HOME_POSITION")[0]
    assert abs(gp.relative_alt - 20_000) <= 1, got  # 30 m up, home 10 m up
    assert abs(home.latitude - math.degrees(fix[0]) * 1e7) <= 1
    # both AMSL on the wire (the geoid undulation taken off our ellipsoidal heights)
    n = geoid.undulation(fix[0], fix[1]) or 0.0
    assert abs(home.altitude - round((fix[2] - n) * 1000)) <= 1
    n_sol = geoid.undulation(sol.lla[0], sol.lla[1]) or 0.0
    assert abs(gp.alt - round((sol.lla[2] - n_sol) * 1000)) <= 1

    # the autopilot's HOME_POSITION (system 1, e.g. through a MAVLink router) wins
    rig.peer.mav.srcSystem, rig.peer.mav.srcComponent = 1, 1
    ap_home = (473_977_000, 85_456_000, 290_000)  # 290 m
    rig.peer.mav.home_position_send(*ap_home, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)
    rig.exchange(lambda got: rig.link.home_source == "autopilot")
    rig.clock.t += 0.2
    rig.link.send_solution(sol)
    rig.exchange(kinds("GLOBAL_POSITION_INT", "HOME_POSITION"))
    gp, home = rig.of("GLOBAL_POSITION_INT")[0], rig.of("HOME_POSITION")[0]
    # its altitude is AMSL: home is kept ellipsoidal (the undulation added), sent back AMSL
    n_ap = geoid.undulation(math.radians(47.3977), math.radians(8.5456)) or 0.0
    assert abs(gp.relative_alt - round((sol.lla[2] - 290.0 - n_ap) * 1000)) <= 1
    assert (home.latitude, home.longitude) == ap_home[:2]
    assert abs(home.altitude - ap_home[2]) <= 1
    rig.link.see_fix(fix)  # a fix does not override the autopilot's home
    assert rig.link.home_source == "autopilot"

    # HOME_POSITION is repeated every 5 s, not at every poll
    rig.exchange(lambda got: False, 0.3)
    assert not rig.of("HOME_POSITION")
    rig.clock.t += 5.0
    rig.exchange(kinds("HOME_POSITION"))


def test_parameter_and_version_requests_answered_for_our_system_only(rig: Rig) -> None:
    peer = rig.peer
    peer.mav.param_request_list_send(7, 1)  # another vehicle's
    peer.mav.param_request_list_send(SYSID, 1)
    got = rig.exchange(lambda got: sum(m.get_type() == "PARAM_VALUE" for m in got) >= 3)
    values = {m.param_id: m for m in rig.of("PARAM_VALUE")}
    assert len(values) == 3 and all(m.param_count == 3 for m in values.values()), got
    assert sorted(m.param_index for m in values.values()) == [0, 1, 2]
    assert values["VDM_SYSID"].param_value == SYSID
    assert values["VDM_RATE_HZ"].param_value == pytest.approx(10.0)
    assert rig.svc.counters["qgc_wrong_target"] == 1

    peer.mav.param_request_read_send(SYSID, 1, b"VDM_SIGNED", -1)
    peer.mav.param_set_send(SYSID, 1, b"VDM_SYSID", 7.0, MAV.MAV_PARAM_TYPE_REAL32)
    rig.exchange(lambda got: len(got) >= 2 and all(m.get_type() == "PARAM_VALUE" for m in got))
    answers = [(m.param_id, m.param_value) for m in rig.of("PARAM_VALUE")]
    assert answers == [("VDM_SIGNED", 0.0), ("VDM_SYSID", float(SYSID))]  # read-only
    assert rig.svc.counters["qgc_param_set_refused"] == 1

    cap = MAV.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
    peer.mav.command_long_send(0, 0, cap, 0, 1, 0, 0, 0, 0, 0, 0)  # broadcast: not to us
    peer.mav.command_long_send(SYSID, 1, cap, 0, 1, 0, 0, 0, 0, 0, 0)
    peer.mav.command_long_send(SYSID, 1, MAV.MAV_CMD_REQUEST_MESSAGE, 0, 242, 0, 0, 0, 0, 0, 0)
    peer.mav.command_long_send(SYSID, 1, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    rig.exchange(lambda got: len(rig.of("COMMAND_ACK")) >= 3 and bool(rig.of("AUTOPILOT_VERSION")))
    acks = {m.command: m.result for m in rig.of("COMMAND_ACK")}
    assert acks == {
        cap: MAV.MAV_RESULT_ACCEPTED,
        MAV.MAV_CMD_REQUEST_MESSAGE: MAV.MAV_RESULT_TEMPORARILY_REJECTED,  # no home yet
        MAV.MAV_CMD_COMPONENT_ARM_DISARM: MAV.MAV_RESULT_UNSUPPORTED,
    }
    assert all(m.target_system == 255 and m.target_component == 190 for m in rig.of("COMMAND_ACK"))
    ver = rig.of("AUTOPILOT_VERSION")[0]
    assert ver.capabilities & MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2 and ver.uid == SYSID
    assert rig.svc.counters["qgc_wrong_target"] == 2
    assert rig.svc.counters["qgc_requests"] == 3 + 3  # list, read, set + 3 commands

    rig.link.see_fix(lla([0.0, 0.0, 0.0]))
    peer.mav.command_long_send(SYSID, 1, MAV.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
    rig.exchange(kinds("COMMAND_ACK", "HOME_POSITION"))
    assert rig.of("COMMAND_ACK")[0].result == MAV.MAV_RESULT_ACCEPTED

    # QGroundControl's mission / geofence download on connecting ends at once: nothing held
    peer.mav.mission_request_list_send(SYSID, 1, MAV.MAV_MISSION_TYPE_FENCE)
    rig.exchange(kinds("MISSION_COUNT"))
    count = rig.of("MISSION_COUNT")[0]
    assert (count.count, count.mission_type, count.target_system) == (0, 1, 255)


def test_estimator_flags_follow_health_and_coasting() -> None:
    assert estimator_flags(0, False) == VALID
    assert estimator_flags(hm.AIDING_INNOVATION | hm.COEFFICIENTS, False) == VALID  # advisory
    assert estimator_flags(hm.NUMERIC, False) == 0 and estimator_flags(hm.RUNAWAY, True) == 0
    assert estimator_flags(hm.POSITION_BOUND, False) == VALID & ~HORIZ_POS
    assert estimator_flags(hm.AIRSPEED, False) == VALID & ~PRED_POS
    imu = estimator_flags(hm.IMU_INNOVATION, False)
    assert imu == (VALID & ~PRED_POS) | MAV.ESTIMATOR_ACCEL_ERROR
    assert estimator_flags(0, True) == VALID | MAV.ESTIMATOR_GPS_GLITCH


def test_estimator_status_and_rate_limited_statustext(rig: Rig) -> None:
    link, clock = rig.link, rig.clock
    sol = nav(T0, [0.0, 0.0, -30.0], "vdm")  # sigma (2, 2, 3) m, mode "nav", 30 states
    link.send_solution(sol)
    clock.t += 1.0
    rig.exchange(kinds("ESTIMATOR_STATUS", "STATUSTEXT"))
    est, text = rig.of("ESTIMATOR_STATUS")[0], rig.of("STATUSTEXT")
    assert est.flags == VALID
    assert est.pos_horiz_accuracy == pytest.approx(math.hypot(2.0, 2.0), abs=1e-5)
    assert est.pos_vert_accuracy == pytest.approx(3.0)
    assert [t.text for t in text] == ["VDM mode nav (30 states)"]

    coasting = dataclasses.replace(sol, coasting=True)
    link.send_solution(coasting)
    clock.t += 0.5  # within a second of the last line: held
    rig.exchange(lambda got: False, 0.3)
    assert not rig.of("STATUSTEXT")
    clock.t += 0.6
    rig.exchange(kinds("STATUSTEXT", "ESTIMATOR_STATUS"))
    assert [(t.severity, t.text) for t in rig.of("STATUSTEXT")] == [
        (MAV.MAV_SEVERITY_WARNING, "VDM coasting: no GNSS")
    ]
    assert rig.of("ESTIMATOR_STATUS")[0].flags == VALID | MAV.ESTIMATOR_GPS_GLITCH

    # a flag that flaps back before it could be announced is not announced
    link.send_solution(sol)
    link.send_solution(coasting)
    # a reset and the IMU-innovation bit: one line a second, in the order they happened
    bad = dataclasses.replace(coasting, health=hm.IMU_INNOVATION, health_resets=1)
    link.send_solution(bad)
    lines: list[str] = []
    for _ in range(3):
        clock.t += 1.0
        rig.exchange(kinds("HEARTBEAT"), 0.5)
        lines += [t.text for t in rig.of("STATUSTEXT")]
    assert lines == ["VDM unhealthy: imu_innovation", "VDM health reset #1"]
    assert rig.svc.counters["qgc_statustext"] == 4
