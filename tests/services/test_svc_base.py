"""Session helper and service base over real Zenoh sessions on loopback."""

from __future__ import annotations

import argparse
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import zenoh
from svc_helpers import wait_for

from shared import keys
from shared.messages import GnssPos, Status, decode, encode
from shared.service import Service, ServiceConfig, alive_key
from shared.zenoh_session import (
    ZenohSettings,
    ZenohSettingsError,
    add_zenoh_args,
    settings_from_args,
)


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_zenoh_args(p)
    return p.parse_args(argv)


def test_settings_yaml_then_cli(tmp_path: Path) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "zenoh:\n  mode: client\n  connect: [tcp/10.0.0.1:7447]\n"
        "  multicast_scouting: true\n  cfg: {'timestamping/enabled': true}\n"
    )
    s = settings_from_args(_parse(["--config", str(cfg)]))
    assert s.mode == "client" and s.connect == ("tcp/10.0.0.1:7447",)
    assert s.multicast_scouting is True
    assert s.extra == (("timestamping/enabled", "true"),)
    s = settings_from_args(
        _parse(
            [
                "--config",
                str(cfg),
                "--mode",
                "peer",
                "--connect",
                "tcp/127.0.0.1:1",
                "--multicast-scouting",
                "off",
                "--cfg",
                "queries_default_timeout:5000",
            ]
        )
    )
    assert (s.mode, s.connect, s.multicast_scouting) == ("peer", ("tcp/127.0.0.1:1",), False)
    assert s.extra[-1] == ("queries_default_timeout", "5000")
    conf = s.to_config().get_json("queries_default_timeout")
    assert conf == "5000"


def test_settings_errors_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(ZenohSettingsError, match="mode"):
        ZenohSettings(mode="bogus")
    with pytest.raises(ZenohSettingsError, match="endpoint"):
        ZenohSettings(connect=("nonsense",))
    with pytest.raises(ZenohSettingsError, match="KEY:VALUE"):
        settings_from_args(_parse(["--cfg", "novalue"]))
    bad = tmp_path / "b.yaml"
    bad.write_text("zenoh:\n  lisen: [x]\n")
    with pytest.raises(ZenohSettingsError, match="lisen"):
        settings_from_args(_parse(["--config", str(bad)]))


def test_default_peer_listens_on_loopback_only() -> None:
    conf = ZenohSettings().to_config()
    assert "127.0.0.1" in conf.get_json("listen/endpoints")
    assert conf.get_json("scouting/multicast/enabled") == "false"


def test_service_status_liveliness_and_rejects(
    session: zenoh.Session, client_settings: ZenohSettings
) -> None:
    got: list[Status] = []
    status_key = keys.status_key("probe")
    _sub = session.declare_subscriber(
        status_key,
        lambda s: got.append(decode(s.payload.to_bytes())),  # type: ignore[arg-type]
    )
    config = ServiceConfig(name="probe", zenoh=client_settings)
    handled: list[str] = []
    with (
        zenoh.open(client_settings.to_config()) as svc_session,
        Service(svc_session, config) as svc,
    ):
        svc.subscribe("sensor/**")

        def handle(key: str, payload: bytes) -> None:
            if svc.decode(payload, key) is not None:
                handled.append(key)

        t = threading.Thread(target=svc.run_forever, args=(handle,))
        t.start()
        try:
            good = encode(GnssPos(t_ns=1, source="t", lla=(0.1, 0.2, 3.0), sigma_ned=(1, 1, 1)))
            pub = session.declare_publisher(keys.key(keys.GNSS_POS))
            assert wait_for(lambda: svc.counters["received"] > 0 or (pub.put(good) and False), 10)
            pub.put(b"\x01garbage")
            pub.put(
                encode(
                    GnssPos(t_ns=1, source="t", lla=(0.1, 0.2, 3.0), sigma_ned=(1, 1, 1))
                ).replace(b"\xa1v\x01", b"\xa1v\x07")
            )
            assert wait_for(lambda: svc.counters["rejected"] >= 2)
            assert wait_for(lambda: any(s.counters.get("rejected", 0) >= 2 for s in got), 5)
            replies = list(session.get(status_key, timeout=5))
            st = decode(replies[0].ok.payload.to_bytes())  # type: ignore[union-attr]
            assert isinstance(st, Status) and st.source == "probe"
            assert set(st.counters) >= {"received", "rejected", "late", "dropped"}
            assert "proc_mean_ms" in st.metrics

            # the token reaches the router asynchronously: ask again until it is there
            def one_token() -> bool:
                return len(list(session.liveliness().get(alive_key("probe"), timeout=2))) == 1

            assert wait_for(one_token, 15)
        finally:
            config.stop.set()
            t.join(5)
    assert not t.is_alive()
    assert handled and all(k == keys.key(keys.GNSS_POS) for k in handled)


def _flood(
    session: zenoh.Session,
    client_settings: ZenohSettings,
    suffix: str,
    payloads: list[bytes],
    make_handle: Callable[[Service], Callable[[str, bytes], None]],
    before_put: Callable[[int], None] | None = None,
) -> Service:
    """A slow consumer (``make_handle(svc)``, inbox of 10) on ``suffix`` behind a BLOCK
    publisher of ``payloads`` (``before_put(i)`` called before the i-th put); returns the
    service once every payload is handled or dropped."""
    config = ServiceConfig(
        name="slow", zenoh=client_settings, args=argparse.Namespace(inbox_size=10)
    )
    n = len(payloads)
    svc_session = zenoh.open(client_settings.to_config())
    with svc_session, Service(svc_session, config) as svc:
        svc.subscribe(suffix)
        t = threading.Thread(target=svc.run_forever, args=(make_handle(svc),))
        t.start()
        try:
            pub = session.declare_publisher(
                keys.key(suffix), congestion_control=zenoh.CongestionControl.BLOCK
            )
            assert wait_for(lambda: pub.matching_status.matching, 10)  # type: ignore[attr-defined]
            for i, payload in enumerate(payloads):
                if before_put is not None:
                    before_put(i)
                pub.put(payload)
            wait_for(lambda: svc.counters["received"] + svc.counters["dropped"] >= n, 20)
        finally:
            config.stop.set()
            t.join(5)
    return svc


class _StallOnce:
    """A consumer's stall: on its first call it waits (at most 20 s) until ``dropped`` samples
    have found the inbox full, then sets ``resumed``; every call takes 1 ms. Waiting on the
    counter rather than on a fixed slowness makes the overflow certain: with a plain 1-ms
    consumer a fresh clone's run lost no run of samples longer than 2 s of flight, and the test
    failed on timing, not on the service."""

    def __init__(self, svc: Service, dropped: int) -> None:
        self.svc, self.dropped = svc, dropped
        self.resumed = threading.Event()

    def __call__(self) -> None:
        if not self.resumed.is_set():
            wait_for(lambda: self.svc.counters["dropped"] >= self.dropped, 20, 0.005)
            self.resumed.set()
        time.sleep(0.001)


def test_full_inbox_drops_and_counts(
    session: zenoh.Session, client_settings: ZenohSettings
) -> None:
    """A slow consumer (stalled until the inbox of 10 overflows, then 1 ms per sample) behind a
    BLOCK publisher of 400 samples."""
    n = 400
    handled: list[int] = []

    def make_handle(svc: Service) -> Callable[[str, bytes], None]:
        stall = _StallOnce(svc, 1)

        def handle(_key: str, _payload: bytes) -> None:
            stall()
            handled.append(1)

        return handle

    payloads = [encode(GnssPos(t_ns=i, source="t", lla=(0.1, 0.2, 3.0), sigma_ned=(1, 1, 1)))
                for i in range(n)]  # fmt: skip
    svc = _flood(session, client_settings, keys.IMU, payloads, make_handle)
    assert svc.counters["dropped"] > 0 and len(handled) + svc.counters["dropped"] == n


def test_stamps_after_dropped_samples_are_not_future(
    session: zenoh.Session, client_settings: ZenohSettings
) -> None:
    """Samples 0.1 s apart into an inbox of 10 behind a consumer stalled until 100 have been
    dropped, then 1 ms per sample; the publisher holds its 200th sample until the consumer has
    resumed and emptied its inbox, so samples come after a loss of at least 18.9 s of flight.
    The first sample after each loss re-learns the flight clock (a gap marker,
    ``clock_resyncs``) instead of being rejected as far-future."""
    stamps: list[int] = []
    stalls: list[_StallOnce] = []

    def make_handle(svc: Service) -> Callable[[str, bytes], None]:
        stall = _StallOnce(svc, 100)
        stalls.append(stall)

        def handle(key: str, payload: bytes) -> None:
            stall()
            msg = svc.decode(payload, key)
            if msg is not None:
                stamps.append(msg.t_ns)

        return handle

    payloads = [encode(GnssPos(t_ns=(1 + i) * 100_000_000, source="t", lla=(0.1, 0.2, 3.0),
                               sigma_ned=(1, 1, 1))) for i in range(3000)]  # fmt: skip

    def before_put(i: int) -> None:
        if i == 200:  # the rest only once the consumer has resumed and drained its inbox
            assert stalls[0].resumed.wait(20), "the consumer never resumed"
            assert wait_for(lambda: stalls[0].svc.backlog() == 0, 20, 0.001)

    svc = _flood(session, client_settings, keys.GNSS_POS, payloads, make_handle, before_put)
    gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
    assert max(gaps) > 2_000_000_000  # more than max_ahead_s of flight was lost at once
    assert svc.counters["future"] == 0 and svc.stamps.resyncs > 0
    assert svc.status().counters["clock_resyncs"] == svc.stamps.resyncs
