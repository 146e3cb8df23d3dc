"""Fixtures for the service-graph tests: a real Zenoh router on a loopback port."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import zenoh
from svc_helpers import free_port

from shared.zenoh_session import ZenohSettings


@pytest.fixture()
def router_endpoint() -> Iterator[str]:
    """A Zenoh router session in this process; yields its endpoint."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    settings = ZenohSettings(mode="router", listen=(ep,), connect=())
    session = zenoh.open(settings.to_config())
    try:
        yield ep
    finally:
        session.close()


@pytest.fixture()
def client_settings(router_endpoint: str) -> ZenohSettings:
    """Peer settings connected to the test router, with a loopback listener."""
    return ZenohSettings(mode="peer", listen=("tcp/127.0.0.1:0",), connect=(router_endpoint,))


@pytest.fixture()
def session(client_settings: ZenohSettings) -> Iterator[zenoh.Session]:
    """A test peer session."""
    s = zenoh.open(client_settings.to_config())
    try:
        yield s
    finally:
        s.close()
