"""The onboard router process relays between a service peer and a client; both exit 0."""

from __future__ import annotations

import os
import subprocess
import sys

import zenoh
from svc_helpers import REPO, free_port, spawn_service, stop_service, wait_for

from shared.service import alive_key
from shared.zenoh_session import ZenohSettings


def _open_client(ep: str) -> zenoh.Session | None:
    try:
        return zenoh.open(ZenohSettings(mode="client", connect=(ep,)).to_config())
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
