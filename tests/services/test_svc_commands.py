"""Commands are typed, answered on ``ack/<service>`` and counted (``shared.commands``), over real
Zenoh sessions: the ingest service in this process, the ground station a second session."""

from __future__ import annotations

import threading

import msgpack
import zenoh
from svc_helpers import wait_for

from services.ingest.service import Ingest
from services.outage import outage_command, send
from shared import keys
from shared.commands import parse
from shared.messages import (
    CommandAck,
    GnssOutageCommand,
    MessageError,
    ReduceStateCommand,
    decode,
    encode,
)
from shared.service import ServiceConfig
from shared.zenoh_session import ZenohSettings


def test_parse_fixes_the_kind_by_the_key() -> None:
    cmd = GnssOutageCommand(t_ns=5, source="cli", active=True, duration_s=3.0)
    assert parse(keys.CMD_GNSS_OUTAGE, encode(cmd)) == cmd
    assert parse(keys.CMD_REDUCE_STATE, encode(ReduceStateCommand(1, "cli"))).KIND == (
        "reduce_state"
    )
    for suffix, payload, words in (
        (keys.CMD_REDUCE_STATE, b"\x01", "expected a map"),  # the 1-byte put of the report
        (keys.CMD_REDUCE_STATE, b"\xc1", "malformed"),
        (keys.CMD_REDUCE_STATE, encode(cmd), "expected a reduce_state"),
        (keys.CMD_GNSS_OUTAGE, msgpack.packb(True), "expected a map"),
        ("cmd/self_destruct", encode(cmd), "not a command key"),
    ):
        try:
            parse(suffix, payload)
        except MessageError as exc:
            assert words in str(exc) and suffix in str(exc), exc
        else:
            raise AssertionError(f"{suffix} {payload!r} accepted")


def test_ingest_answers_obeys_and_counts(client_settings: ZenohSettings) -> None:
    acks: list[CommandAck] = []
    lock = threading.Lock()

    def on_ack(s: zenoh.Sample) -> None:
        msg = decode(s.payload.to_bytes())
        assert isinstance(msg, CommandAck)
        with lock:
            acks.append(msg)

    with (
        zenoh.open(client_settings.to_config()) as ground,
        zenoh.open(client_settings.to_config()) as svc_session,
        Ingest(svc_session, ServiceConfig(name="ingest", zenoh=client_settings)) as svc,
    ):
        _sub = ground.declare_subscriber(keys.key(f"{keys.ACK}/**"), on_ack)
        stop = threading.Event()
        spinner = threading.Thread(target=lambda: [svc.spin(svc.handle, 0.05)
                                                   for _ in iter(stop.is_set, True)])  # fmt: skip
        spinner.start()
        try:
            pub = ground.declare_publisher(keys.key(keys.CMD_GNSS_OUTAGE))
            assert wait_for(lambda: bool(pub.matching_status.matching), 10)
            good = outage_command(True, 30.0, source="test-ground")
            send(ground, good)
            pub.put(b"\xc1")  # malformed
            pub.put(encode(ReduceStateCommand(7, "test-ground")))  # wrong kind for the key
            bad = GnssOutageCommand(t_ns=8, source="test-ground", active=True, duration_s=-1.0)
            send(ground, bad)  # decodes, but the gate refuses a negative duration
            assert wait_for(lambda: len(acks) >= 4, 10), acks
        finally:
            stop.set()
            spinner.join(5)
        counters = dict(svc.counters)
        active = svc.gate.active
    assert [a.accepted for a in acks] == [True, False, False, False], acks
    assert acks[0].command == keys.CMD_GNSS_OUTAGE and acks[0].command_t_ns == good.t_ns
    assert acks[0].command_source == "test-ground" and acks[0].source == "ingest"
    assert "malformed" in acks[1].reason and acks[1].command_source == ""
    assert "expected a gnss_outage" in acks[2].reason
    assert "duration" in acks[3].reason and acks[3].command_t_ns == 8
    assert counters["commands"] == 1 and counters["cmd_rejected"] == 3, counters
    assert counters["malformed"] == 1 and counters["wrong_kind"] == 1, counters
    assert counters["outages"] == 1 and active
