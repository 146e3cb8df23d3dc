"""The onboard router process relays between a service peer and a client; both exit 0."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import zenoh
from svc_helpers import REPO, free_port, matching, spawn_service, stop_service, wait_for

from shared.service import alive_key
from shared.zenoh_session import ZenohSettings


def _open_client(ep: str, certs: Path | None = None) -> zenoh.Session | None:
    tls = {} if certs is None else {"tls_dir": str(certs), "identity": "ground"}
    try:
        return zenoh.open(ZenohSettings(mode="client", connect=(ep,), **tls).to_config())
    except zenoh.ZError:
        return None  # the router is not listening yet


def test_router_process_relays() -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    router = subprocess.Popen(
        [sys.executable, "-m", "services.router", "--listen", ep],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    svc = spawn_service("time_sync", ep)
    clients: list[zenoh.Session] = []
    try:
        assert wait_for(
            lambda: (
                bool(clients) or (c := _open_client(ep)) is not None and clients.append(c) is None
            ),
            20,
        )
        client = clients[0]
        with client:
            assert wait_for(
                lambda: list(client.liveliness().get(alive_key("time_sync"), timeout=1)), 20
            )
    finally:
        rc_svc, err_svc = stop_service(svc)
        rc_router, err_router = stop_service(router)
    assert rc_svc == 0, err_svc
    assert rc_router == 0, err_router


DEPLOYED = REPO / "deploy" / "zenoh" / "onboard-router.json5"


def test_router_uses_a_given_config_as_written() -> None:
    """The systemd form: the deployed json5's listeners (onboard and ground link) are used,
    not replaced by the default, and its message-size cap is kept."""
    from services.router import build_parser, router_settings

    p = argparse.ArgumentParser()
    build_parser(p)
    conf = router_settings(p.parse_args(["--zenoh-config", str(DEPLOYED)])).to_config()
    assert json.loads(conf.get_json("listen/endpoints")) == [
        "tls/127.0.0.1:7447",
        "tls/0.0.0.0:7448",
    ]
    assert json.loads(conf.get_json("access_control/enabled")) is True
    assert json.loads(conf.get_json("mode")) == "router"
    assert conf.get_json("transport/link/rx/max_message_size") == "131072"
    # a flag given on the command line still overrides the file
    conf = router_settings(
        p.parse_args(["--zenoh-config", str(DEPLOYED), "--listen", "tcp/127.0.0.1:1"])
    ).to_config()
    assert json.loads(conf.get_json("listen/endpoints")) == ["tcp/127.0.0.1:1"]


def test_router_process_opens_every_listener_of_its_file(tmp_path: Path) -> None:
    """The deployed file with its two ports moved to free ones (and its certificates in a
    temporary directory): a certified client reaches the router on both (before the fix the
    second, ground-link listener never opened)."""
    from services.router import secure_args
    from shared.certs import make_all

    make_all(tmp_path, ("router", "ground"))
    onboard, ground = free_port(), free_port()
    eps = [f"tls/127.0.0.1:{onboard}", f"tls/127.0.0.1:{ground}"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    router = subprocess.Popen(
        [sys.executable, "-m", "services.router", *secure_args(tmp_path, eps)],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        for port in (onboard, ground):
            got: list[zenoh.Session] = []
            ep = f"tls/localhost:{port}"
            assert wait_for(
                lambda ep=ep, got=got: bool(got) or _keep(got, _open_client(ep, tmp_path)), 20
            ), port
            got[0].close()
    finally:
        rc, err = stop_service(router)
    assert rc == 0, err


def _keep(into: list[zenoh.Session], s: zenoh.Session | None) -> bool:
    if s is not None:
        into.append(s)
    return s is not None


def test_router_refuses_oversized_messages() -> None:
    """A 10-MB put through the router (default settings) never reaches a subscriber; normal
    samples after it still do. (Clients: two peers would link directly once gossip told them
    of each other, and a service caps what it decodes itself, ``shared.service``.)"""
    from services.router import build_parser, router_settings

    ep = f"tcp/127.0.0.1:{free_port()}"
    p = argparse.ArgumentParser()
    build_parser(p)
    router = zenoh.open(router_settings(p.parse_args(["--listen", ep])).to_config())
    peer = ZenohSettings(mode="client", connect=(ep,))
    sizes: list[int] = []
    try:
        with zenoh.open(peer.to_config()) as sub_s, zenoh.open(peer.to_config()) as pub_s:
            _sub = sub_s.declare_subscriber("t/**", lambda s: sizes.append(len(s.payload)))
            pub = pub_s.declare_publisher("t/x", congestion_control=zenoh.CongestionControl.BLOCK)
            assert wait_for(lambda: matching(pub), 10)
            pub.put(b"a" * 100)
            assert wait_for(lambda: sizes == [100], 10), sizes
            pub.put(b"b" * 10_000_000)
            pub.put(b"c" * 200)
            assert wait_for(lambda: 200 in sizes, 10), sizes
            assert max(sizes) < 1_000_000, sizes
    finally:
        router.close()
