"""Count the router's access-control denials (zenoh reports them only in its log).

zenoh-python exposes no counter for what its access control refuses; the Rust core logs it:
``... is unauthorized to Put (ingress) on <key>`` (TRACE, once per refused message of a known
identity) and ``<zid> did not match any configured ACL subject`` (INFO, once per session
whose identity no subject names: everything of it is then refused silently). :class:`AclCounter`
turns on exactly those two log targets, takes over file descriptor 1 (the core writes its
log to standard output) through a pipe, counts the matching lines, and forwards every other
line to the original standard output unchanged.
"""

from __future__ import annotations

import os
import re
import threading
from collections import Counter

#: log filter: warnings from everything, the access-control decisions in full
LOG_FD = 1  # the core's log goes to standard output
LOG_FILTER = "warn,zenoh::net::routing::interceptor::access_control=trace"
_ANSI = re.compile(rb"\x1b\[[0-9;]*m")
_DENIED = re.compile(rb"is unauthorized to ([A-Za-z/ ]+) \((ingress|egress)\) on (\S+)")
_UNMATCHED = b"did not match any configured ACL subject"


class AclCounter:
    """Counters ``denied`` (refused messages of known identities), ``denied_<kind>`` (per
    message kind, e.g. ``denied_put``) and ``unknown_identity`` (sessions matching no
    subject). Start it before the first zenoh session of the process."""

    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()
        self.last_denied = ""  # "<kind> (<flow>) on <key>" of the newest denial
        self._lock = threading.Lock()
        self._orig_fd: int | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Redirect fd 1 into the counter and enable the access-control log."""
        import zenoh

        read_fd, write_fd = os.pipe()
        self._orig_fd = os.dup(LOG_FD)
        os.dup2(write_fd, LOG_FD)
        os.close(write_fd)
        self._thread = threading.Thread(target=self._pump, args=(read_fd,), daemon=True)
        self._thread.start()
        zenoh.init_log_from_env_or(os.environ.get("RUST_LOG") or LOG_FILTER)

    def snapshot(self) -> dict[str, int]:
        """A copy of the counters."""
        with self._lock:
            return dict(self.counts)

    def feed(self, line: bytes) -> bool:
        """Count one log line; True if it was an access-control line (not forwarded)."""
        plain = _ANSI.sub(b"", line)
        m = _DENIED.search(plain)
        if m is not None:
            kind = m.group(1).decode(errors="replace").strip().lower().replace(" ", "_")
            with self._lock:
                self.counts["denied"] += 1
                self.counts[f"denied_{kind.replace('/', '_')}"] += 1
                self.last_denied = (
                    f"{m.group(1).decode(errors='replace')} ({m.group(2).decode()}) on "
                    f"{m.group(3).decode(errors='replace')}"
                )
            return True
        if _UNMATCHED in plain:
            with self._lock:
                self.counts["unknown_identity"] += 1
            return False  # INFO: worth keeping in the log
        return b"TRACE" in plain and b"access_control" in plain

    def _pump(self, read_fd: int) -> None:
        buf = b""
        with os.fdopen(read_fd, "rb", buffering=0) as r:
            while chunk := r.read(65536):
                buf += chunk
                *lines, buf = buf.split(b"\n")
                out = [ln + b"\n" for ln in lines if not self.feed(ln)]
                if out and self._orig_fd is not None:
                    os.write(self._orig_fd, b"".join(out))
