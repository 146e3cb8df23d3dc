"""Bad samples over real Zenoh sessions: each is rejected at decode with its reason in the
service's status, the good samples around it go through, the recorder's log stays readable."""

from __future__ import annotations

import threading
from pathlib import Path

import zenoh
from svc_helpers import matching, wait_for

from shared import keys
from shared.flightlog import FlightInfo, read_flight
from shared.limits import load_limits
from shared.messages import ControlCommand, GnssPos, ImuSample, Message, NavSolution, encode
from shared.service import Service, ServiceConfig
from shared.zenoh_session import ZenohSettings
from vdm_estimator.config import resolve_config_path

T0 = 1_400_000_000 * 10**9
S = 10**9


def _imu(t: int, f: float = 0.0) -> ImuSample:
    return ImuSample(t, "t", (f, 0.0, -9.8), (0.0, 0.0, 0.0), 0.01)


def test_bad_samples_are_rejected_with_their_reason(
    session: zenoh.Session, client_settings: ZenohSettings
) -> None:
    config = ServiceConfig(name="probe", zenoh=client_settings)
    got: list[Message] = []
    with zenoh.open(client_settings.to_config()) as svc_s, Service(svc_s, config) as svc:
        svc.limits = load_limits(resolve_config_path("tp2"))
        svc.subscribe_ordered("sensor", (keys.IMU, keys.GNSS_POS))
        svc.subscribe(keys.CC)

        def handle(key: str, payload: bytes) -> None:
            msg = svc.decode(payload, key)
            if msg is not None:
                got.append(msg)

        th = threading.Thread(target=svc.run_forever, args=(handle,))
        th.start()
        try:
            block = zenoh.CongestionControl.BLOCK
            imu = session.declare_publisher(keys.key(keys.IMU), congestion_control=block)
            gnss = session.declare_publisher(keys.key(keys.GNSS_POS), congestion_control=block)
            cc = session.declare_publisher(keys.key(keys.CC), congestion_control=block)
            assert wait_for(lambda: matching(imu) and matching(gnss) and matching(cc), 10)
            sent = []
            for i in range(1, 101):
                t = T0 + i * S // 100
                imu.put(encode(_imu(t)))
                sent.append(t)
                if i == 20:
                    imu.put(encode(_imu(t + 600 * S)))  # future (+600 s)
                    gnss.put(encode(GnssPos(t + 86_400 * S, "t", (0.8, 0.1, 300.0), (1, 1, 1))))
                    imu.put(encode(_imu(t, 1e300)))  # beyond full scale
                    gnss.put(encode(GnssPos(t, "t", (0.8, 0.1, 300.0), (0.0, 1.0, 1.0))))
                    cc.put(encode(ControlCommand(t, "t", tuple([0.1] * 12))))
                    imu.put(b"\x80" * 10_000_000)  # 10 MB
                    gnss.put(encode(NavSolution(t, "t", (0.8, 0.1, 3.0), (0, 0, 0),
                                                (1, 0, 0, 0), (1, 1, 1), (1, 1, 1), (1, 1, 1),
                                                (0, 0, 0), 15, "x")))  # fmt: skip
            assert wait_for(lambda: len(got) >= 100, 15), len(got)
            assert wait_for(lambda: svc.counters["oversize"] == 1, 5)
        finally:
            config.stop.set()
            th.join(5)
    c = svc.status().counters
    assert [m.t_ns for m in got if isinstance(m, ImuSample)] == sent
    assert c["future"] == 2 and c["out_of_range"] == 1 and c["bad_sigma"] == 1
    assert c["bad_actuators"] == 1 and c["oversize"] == 1 and c["wrong_kind"] == 0
    assert c["rejected"] == 6 and c["clock_jumps"] == 0
    # the NavSolution on a sensor key decodes (the probe asks for no type): the estimators do
    assert any(isinstance(m, NavSolution) for m in got)


def test_recorder_rejects_a_wrong_kind_on_a_key(
    session: zenoh.Session, client_settings: ZenohSettings, tmp_path: Path
) -> None:
    from services.recorder.service import Recorder
    from services.recorder.sink import RotatingSink

    out = tmp_path / "rec.mcap"
    config = ServiceConfig(name="recorder", zenoh=client_settings)
    info = FlightInfo("recorded", "tp2", T0, 0.0, ())
    sink = RotatingSink(out, lambda: info, keys.DEFAULT_VEHICLE)
    with (
        zenoh.open(client_settings.to_config()) as rec_s,
        Recorder(rec_s, config, sink) as rec,
    ):
        th = threading.Thread(target=rec.run_forever, args=(rec.handle,))
        th.start()
        try:
            pub = session.declare_publisher(
                keys.key(keys.IMU), congestion_control=zenoh.CongestionControl.BLOCK
            )
            other = session.declare_publisher(
                keys.key("custom/x"), congestion_control=zenoh.CongestionControl.BLOCK
            )
            assert wait_for(lambda: matching(pub) and matching(other), 10)
            for i in range(1, 11):
                pub.put(encode(_imu(T0 + i * S // 100)))
            pub.put(encode(GnssPos(T0, "t", (0.8, 0.1, 300.0), (1, 1, 1))))  # wrong kind
            other.put(encode(_imu(T0 + S)))  # an unknown key: its first kind fixes it
            other.put(encode(GnssPos(T0, "t", (0.8, 0.1, 300.0), (1, 1, 1))))
            assert wait_for(lambda: rec.counters["written"] >= 11, 10)
            assert wait_for(lambda: rec.counters["wrong_kind"] >= 2, 10)
        finally:
            config.stop.set()
            th.join(5)
            sink.close()
    log = read_flight(out)
    assert log.count(keys.IMU) == 10 and log.count("custom/x") == 1
    assert not log.errors
