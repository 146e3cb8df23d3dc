"""systemd's service notification protocol (``sd_notify(3)``), without a dependency.

Under a unit with ``Type=notify`` and/or ``WatchdogSec=``, systemd puts the path of a unix
datagram socket in ``$NOTIFY_SOCKET`` (a leading ``@`` names an abstract socket) and, with a
watchdog, the interval in ``$WATCHDOG_USEC`` (and the pid it is meant for in ``$WATCHDOG_PID``).
The service sends newline-separated ``KEY=VALUE`` assignments as one datagram: ``READY=1`` once
it serves, ``WATCHDOG=1`` at least every interval (here: every half of it), ``STOPPING=1`` on
the way out. Outside systemd (no ``$NOTIFY_SOCKET``) every call does nothing.
"""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Mapping

log = logging.getLogger(__name__)


def _address(path: str) -> str | bytes:
    """The socket address of ``$NOTIFY_SOCKET`` (``@name``: the abstract ``\\0name``)."""
    return b"\0" + path[1:].encode() if path.startswith("@") else path


class Notifier:
    """Sends notifications to systemd; ``watchdog_s`` is the keep-alive period (half of
    ``$WATCHDOG_USEC``), None without a watchdog for this process."""

    def __init__(self, env: Mapping[str, str] | None = None) -> None:
        env = os.environ if env is None else env
        self.path = env.get("NOTIFY_SOCKET") or None
        self.watchdog_s: float | None = None
        usec, pid = env.get("WATCHDOG_USEC"), env.get("WATCHDOG_PID")
        if usec and (not pid or pid == str(os.getpid())):
            try:
                self.watchdog_s = int(usec) / 2e6
            except ValueError:
                log.warning("sd_notify: ignoring WATCHDOG_USEC=%r (not an integer)", usec)
        self.failed = 0  # notifications that could not be sent
        self._sock: socket.socket | None = None

    @property
    def enabled(self) -> bool:
        """Whether a notification socket is given."""
        return self.path is not None

    def send(self, *assignments: str) -> bool:
        """Send ``KEY=VALUE`` assignments in one datagram; False (counted in ``failed``, logged
        once) if it could not be sent or there is no socket."""
        if self.path is None:
            return False
        try:
            if self._sock is None:
                self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
            self._sock.sendto("\n".join(assignments).encode(), _address(self.path))
        except OSError as exc:
            self.failed += 1
            if self.failed == 1:
                log.warning("sd_notify: cannot notify %s: %s", self.path, exc)
            return False
        return True

    def ready(self) -> bool:
        """``READY=1``: the service serves."""
        return self.send("READY=1")

    def watchdog(self) -> bool:
        """``WATCHDOG=1``: the keep-alive."""
        return self.send("WATCHDOG=1")

    def stopping(self) -> bool:
        """``STOPPING=1``: the service is stopping."""
        return self.send("STOPPING=1")

    def close(self) -> None:
        """Close the socket."""
        if self._sock is not None:
            self._sock.close()
            self._sock = None
