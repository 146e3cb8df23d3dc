"""systemd notifications (``shared.sd_notify``) through a real unix datagram socket: a service
says ``READY=1`` once declared, ``WATCHDOG=1`` from its loop and ``STOPPING=1`` on the way out."""

from __future__ import annotations

import os
import socket
import threading
from pathlib import Path

import pytest
import zenoh

from shared.sd_notify import Notifier
from shared.service import Service, ServiceConfig
from shared.zenoh_session import ZenohSettings


def datagrams(sock: socket.socket) -> list[str]:
    """Every datagram waiting on ``sock``."""
    out = []
    sock.setblocking(False)
    while True:
        try:
            out.append(sock.recv(4096).decode())
        except BlockingIOError:
            return out


@pytest.fixture()
def notify_socket(tmp_path: Path) -> socket.socket:
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(str(tmp_path / "notify"))
    return sock


def test_service_notifies_ready_watchdog_and_stopping(
    notify_socket: socket.socket, client_settings: ZenohSettings, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("NOTIFY_SOCKET", notify_socket.getsockname())
    monkeypatch.setenv("WATCHDOG_USEC", "2000000")  # WatchdogSec=2: keep-alive every <= 1 s
    monkeypatch.setenv("WATCHDOG_PID", str(os.getpid()))
    config = ServiceConfig(name="probe", zenoh=client_settings)
    with zenoh.open(client_settings.to_config()) as s, Service(s, config) as svc:
        assert svc.notifier.watchdog_s == 1.0
        first = datagrams(notify_socket)
        assert "READY=1" in first, first
        timer = threading.Timer(2.5, svc.stop.set)
        timer.start()
        svc.run_forever(lambda k, p: None)  # idle loop: status each second, keep-alive with it
        loop = datagrams(notify_socket)
    assert loop.count("WATCHDOG=1") >= 2, loop  # ~2.5 s of loop
    assert datagrams(notify_socket) == ["STOPPING=1"]
    assert svc.notifier.failed == 0


def test_watchdog_for_another_pid_or_no_socket_is_off(tmp_path: Path) -> None:
    n = Notifier(
        {"NOTIFY_SOCKET": str(tmp_path / "x"), "WATCHDOG_USEC": "1000", "WATCHDOG_PID": "1"}
    )
    assert n.enabled and n.watchdog_s is None
    assert not n.ready() and n.failed == 1  # nobody listens on that path: counted, no raise
    off = Notifier({})
    assert not off.enabled and not off.ready() and off.failed == 0


def test_abstract_socket_address() -> None:
    name = f"vdmnav-test-{os.getpid()}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind("\0" + name)
    with sock:
        n = Notifier({"NOTIFY_SOCKET": "@" + name})
        assert n.send("READY=1", "STATUS=flying")
        assert sock.recv(100) == b"READY=1\nSTATUS=flying"
        n.close()
