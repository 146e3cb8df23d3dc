"""GCS bridge <-> a pymavlink peer posing as QGroundControl over real UDP on loopback."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh
from svc_helpers import free_port, matching, spawn_service, stop_service, wait_for
from synth import T0, lla, nav

from shared import keys
from shared.messages import GnssOutageCommand, decode, encode

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

SYSID = 42


def test_qgc_sees_vehicle_and_commands_outage(
    session: zenoh.Session, router_endpoint: str, tmp_path: Path
) -> None:
    port = free_port()
    qgc: Any = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common"
    )
    cmds: list[GnssOutageCommand] = []
    _sub = session.declare_subscriber(
        keys.key(keys.CMD_GNSS_OUTAGE),
        lambda s: cmds.append(decode(s.payload.to_bytes())),  # type: ignore[arg-type]
    )
    proc = spawn_service(
        "gcs_bridge",
        router_endpoint,
        "--rrd",
        str(tmp_path / "q.rrd"),
        "--qgc",
        f"udpout:127.0.0.1:{port}",
        "--qgc-sysid",
        str(SYSID),
    )
    seen: dict[str, Any] = {}
    acks: dict[int, int] = {}
    rates = (0.05, -0.1, 0.2)
    sol = dataclasses.replace(nav(T0, [10.0, 20.0, -30.0], "vdm"), omega_b=rates)
    wanted = ("AUTOPILOT_VERSION", "PARAM_VALUE", "ESTIMATOR_STATUS", "STATUSTEXT")
    try:
        pub = session.declare_publisher(keys.key(keys.NAV_VDM))
        assert wait_for(lambda: matching(pub), 20)
        end = time.monotonic() + 15
        sent_cmd = False
        while time.monotonic() < end and not (
            len(acks) == 2 and cmds and all(k in seen for k in wanted)
        ):
            pub.put(encode(sol))
            while (m := qgc.recv_match(blocking=False)) is not None:
                if m.get_srcSystem() == SYSID:
                    seen[m.get_type()] = m
                    if m.get_type() == "COMMAND_ACK":
                        acks[m.command] = m.result
            if "HEARTBEAT" in seen and not sent_cmd:
                qgc.mav.command_long_send(SYSID, 1, 31010, 0, 1.0, 300.0, 0, 0, 0, 0, 0)
                qgc.mav.command_long_send(SYSID, 1, 520, 0, 1.0, 0, 0, 0, 0, 0, 0)
                qgc.mav.param_request_list_send(SYSID, 1)
                sent_cmd = True
            time.sleep(0.05)
    finally:
        qgc.close()
        rc, err = stop_service(proc)
    assert rc == 0, err
    hb = seen["HEARTBEAT"]
    assert hb.type == mavutil.mavlink.MAV_TYPE_FIXED_WING and hb.get_srcComponent() == 1
    gp = seen["GLOBAL_POSITION_INT"]
    exp = lla([10.0, 20.0, -30.0])
    assert (
        abs(gp.lat - math.degrees(exp[0]) * 1e7) <= 1
        and abs(gp.lon - math.degrees(exp[1]) * 1e7) <= 1
    )
    att = seen["ATTITUDE"]
    assert (att.rollspeed, att.pitchspeed, att.yawspeed) == pytest.approx(rates, abs=1e-6)
    assert acks == {31010: mavutil.mavlink.MAV_RESULT_ACCEPTED, 520: 0}, acks
    assert seen["PARAM_VALUE"].param_count == 3 and seen["AUTOPILOT_VERSION"].uid == SYSID
    assert seen["STATUSTEXT"].text == "VDM mode nav (30 states)"
    assert len(cmds) == 1 and cmds[0].active and cmds[0].duration_s == 300.0


def test_signed_link_obeys_only_signed_commands_for_our_system(
    session: zenoh.Session, router_endpoint: str, tmp_path: Path
) -> None:
    """With a signing key: an unsigned command, one signed with another key and a broadcast
    (target 0) are not obeyed and are counted; the signed command to our sysid is, and what
    the bridge sends is signed."""
    from svc_helpers import query_status

    key_file = tmp_path / "mavlink.key"
    key_file.write_text("correct horse battery staple\n")  # a passphrase: key = its SHA-256
    from services.gcs_bridge.qgc_signing import load_signing_key

    key = load_signing_key(key_file)
    port = free_port()
    qgc: Any = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common"
    )
    cmds: list[GnssOutageCommand] = []
    _sub = session.declare_subscriber(
        keys.key(keys.CMD_GNSS_OUTAGE),
        lambda s: cmds.append(decode(s.payload.to_bytes())),  # type: ignore[arg-type]
    )
    proc = spawn_service(
        "gcs_bridge", router_endpoint, "--rrd", str(tmp_path / "q.rrd"),
        "--qgc", f"udpout:127.0.0.1:{port}", "--qgc-sysid", str(SYSID),
        "--qgc-signing-key", str(key_file),
    )  # fmt: skip
    acks: list[Any] = []
    status: Any = None
    try:
        assert wait_for(lambda: qgc.recv_match(type="HEARTBEAT", blocking=False) is not None, 20)
        qgc.mav.command_long_send(SYSID, 1, 31010, 0, 1.0, 10.0, 0, 0, 0, 0, 0)  # unsigned
        qgc.setup_signing(b"\x07" * 32, sign_outgoing=True)
        qgc.mav.command_long_send(SYSID, 1, 31010, 0, 1.0, 20.0, 0, 0, 0, 0, 0)  # wrong key
        qgc.setup_signing(key, sign_outgoing=True)
        qgc.mav.command_long_send(0, 0, 31010, 0, 1.0, 30.0, 0, 0, 0, 0, 0)  # broadcast
        qgc.mav.command_long_send(SYSID, 1, 31010, 0, 1.0, 40.0, 0, 0, 0, 0, 0)  # the real one

        def acked() -> bool:
            while (m := qgc.recv_match(type="COMMAND_ACK", blocking=False)) is not None:
                acks.append(m)
            return bool(acks) and bool(cmds)

        assert wait_for(acked, 15), (acks, cmds)

        def counted() -> bool:
            nonlocal status
            status = query_status(session, "gcs_bridge")
            c = status.counters if status is not None else {}
            return c.get("qgc_bad_signature", 0) >= 2 and c.get("qgc_wrong_target", 0) >= 1

        assert wait_for(counted, 10, 0.3), status
        good_sig = qgc.mav.signing.goodsig_count
    finally:
        qgc.close()
        rc, err = stop_service(proc)
    assert rc == 0, err
    assert [c.duration_s for c in cmds] == [40.0], cmds
    assert len(acks) == 1 and acks[0].result == mavutil.mavlink.MAV_RESULT_ACCEPTED
    assert good_sig >= 1  # the bridge's messages carry a valid signature
    assert status.counters["qgc_commands"] == 1
