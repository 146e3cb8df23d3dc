"""Helpers for the service-graph tests (subprocess services, polling)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def spawn_service(name: str, endpoint: str, *extra: str) -> subprocess.Popen[bytes]:
    """Start ``python -m services.<name>`` as a peer of the test router."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    cmd = [sys.executable, "-m", f"services.{name}", "--connect", endpoint, *extra]
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def stop_service(proc: subprocess.Popen[bytes], timeout_s: float = 5.0) -> tuple[int, str]:
    """SIGTERM a service; returns (exit code, stderr text)."""
    proc.terminate()
    try:
        _, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        return -999, err.decode(errors="replace")
    return proc.returncode, err.decode(errors="replace")


def wait_for(pred: object, timeout_s: float = 10.0, period_s: float = 0.05) -> bool:
    """Poll ``pred()`` until true or timeout."""
    assert callable(pred)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(period_s)
    return bool(pred())


def query_status(session: object, service: str) -> object:
    """The status a service's queryable returns now (a Status message), or None."""
    from shared import keys
    from shared.messages import decode

    for reply in session.get(keys.status_key(service), timeout=2):  # type: ignore[attr-defined]
        if reply.ok is not None:
            return decode(reply.ok.payload.to_bytes())
    return None


def matching(pub: object) -> bool:
    """Whether a publisher has matching subscribers."""
    status = pub.matching_status  # type: ignore[attr-defined]
    return bool(getattr(status, "matching", status))


class StampCollector:
    """A subscriber on every key of the default vehicle: the stamps (``t_ns``) of the samples
    received, by key suffix, in arrival order (``seen``, guarded by ``lock``)."""

    def __init__(self, session: Any) -> None:
        from shared import keys
        from shared.messages import decode

        self.seen: defaultdict[str, list[int]] = defaultdict(list)
        self.lock = threading.Lock()

        def on(sample: Any) -> None:
            msg = decode(sample.payload.to_bytes())
            with self.lock:
                self.seen[keys.suffix_of(str(sample.key_expr))].append(msg.t_ns)

        self._sub = session.declare_subscriber(keys.key("**"), on)
