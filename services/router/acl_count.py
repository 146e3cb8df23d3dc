"""Count the router's access-control denials (zenoh reports them only in its log).

zenoh-python exposes no counter for what its access control refuses; the Rust core (1.10) logs
it, and only partly:

- ``<zid> did not match any configured ACL subject`` (INFO): once per session whose identity
  no subject names; everything of that session is then refused, silently;
- ``... is unauthorized to Put (ingress) on <key>`` (TRACE): once per refused message on a key
  the sender had not declared (``session.put``), but only once per key when the key is
  declared (a publisher): the core then caches the decision (a block of lines after
  ``caching permissions for `<key>```, one per message kind, also for keys a session only
  subscribes to) and refuses the key's later messages without a line.

So ``denied`` counts the refused messages the core reports (outside those caching blocks) and
``unknown_identity`` the sessions matching no subject; a refused message on a key its sender
declared is refused but not counted (the count is a lower bound). :class:`AclCounter`
turns on exactly those two log targets, takes over file descriptor 1 (the core writes its
log to standard output) through a pipe, counts the matching lines, and forwards every other
line to the original standard output unchanged.
"""

from __future__ import annotations

import logging
import os
import re
import threading
from collections import Counter

log = logging.getLogger(__name__)

LOG_FD = 1  # the core's log goes to standard output
#: log filters by counting mode: ``all`` reads every access-control decision (the core also
#: writes a line per message on a cached key: measured 2x the router's CPU, 4.8 s instead of
#: 2.4 s for a 60-s flight replayed at 8x); ``sessions`` reads only the unknown identities
LOG_FILTERS = {
    "all": "warn,zenoh::net::routing::interceptor::access_control=trace",
    "sessions": "warn,zenoh::net::routing::interceptor::access_control=info",
}
_ANSI = re.compile(rb"\x1b\[[0-9;]*m")
_DENIED = re.compile(rb"is unauthorized to ([A-Za-z/ ]+) \((ingress|egress)\) on (\S+)")
_UNMATCHED = b"did not match any configured ACL subject"
_CN = re.compile(rb"CertCommonName\(([^)]*)\)")
_CACHING = re.compile(rb"caching permissions for `([^`]*)`")


class AclCounter:
    """Counters ``denied`` (refused messages of known identities), ``denied_<kind>`` (per
    message kind, e.g. ``denied_put``) and ``unknown_identity`` (sessions matching no
    subject). Start it before the first zenoh session of the process."""

    def __init__(self, mode: str = "sessions") -> None:
        if mode not in LOG_FILTERS:
            raise ValueError(f"router: --acl-count must be one of {sorted(LOG_FILTERS)}")
        self.mode = mode
        self.counts: Counter[str] = Counter()
        self.last_denied = ""  # "<kind> (<flow>) on <key>" of the newest denial
        self._seen: set[str] = set()  # denials already logged (one line per distinct one)
        self.lines = 0  # log lines read (the cost of counting)
        self._block_key = b""  # key of the caching block being logged (decisions, not messages)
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
        zenoh.init_log_from_env_or(os.environ.get("RUST_LOG") or LOG_FILTERS[self.mode])

    def snapshot(self) -> dict[str, int]:
        """A copy of the counters."""
        with self._lock:
            return dict(self.counts)

    def feed(self, line: bytes) -> bool:
        """Count one log line; True if it was an access-control line (not forwarded)."""
        self.lines += 1
        plain = _ANSI.sub(b"", line)
        c = _CACHING.search(plain)
        if c is not None:
            self._block_key = c.group(1)
            return True
        m = _DENIED.search(plain)
        in_block = m is not None and m.group(3) == self._block_key
        if not in_block and b" is authorized to " not in plain:
            self._block_key = b""
        if m is not None and in_block:
            return True  # a cached decision, not a message
        if m is not None:
            kind = m.group(1).decode(errors="replace").strip().lower().replace(" ", "_")
            cn = _CN.search(plain)
            what = (
                f"{m.group(1).decode(errors='replace')} ({m.group(2).decode()}) on "
                f"{m.group(3).decode(errors='replace')} by "
                f"{cn.group(1).decode(errors='replace') if cn else 'a session without a name'}"
            )
            with self._lock:
                self.counts["denied"] += 1
                self.counts[f"denied_{kind.replace('/', '_')}"] += 1
                self.last_denied = what
                first = what not in self._seen
                self._seen.add(what)
            if first:
                log.warning("access control refused %s (logged once)", what)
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
