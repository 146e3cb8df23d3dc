"""The recorder's output: a flight log that survives a full disk, an unwritable directory and a
kill -9.

:class:`RotatingSink` owns the current :class:`FlightLogWriter`:

- it flushes the open chunk every ``flush_s`` (<= 1 s of data: a kill -9 loses at most that;
  ``vdmnav log repair`` then makes the file whole);
- a file that cannot be created or written (``OSError``: ENOSPC, EROFS, EACCES, a missing
  directory, ...) is abandoned with one log line; what it could not store (the samples since
  its last flush, then every sample while no file is open) is counted ``unwritten``; a new file
  (the next part: ``NAME.1.mcap``, ``NAME.2.mcap``, ...) is tried every ``retry_s``;
- with ``rotate_s`` a new part is started every that many seconds.

Times are monotonic seconds read through ``clock`` (tests pass their own).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

from shared.flightlog import FlightInfo, FlightLogError, FlightLogWriter

log = logging.getLogger(__name__)

FLUSH_S = 0.5  # default flush period [s]
RETRY_S = 5.0  # default period of the attempts to open a new file after a failure [s]


def part_path(path: Path, n: int) -> Path:
    """Part ``n`` of a recording: the path itself for 0, else ``stem.n.suffix``."""
    return path if n == 0 else path.with_name(f"{path.stem}.{n}{path.suffix}")


class RotatingSink:
    """Writes payloads into the current part of a recording (see module doc)."""

    def __init__(
        self,
        path: Path,
        info: Callable[[], FlightInfo],
        vehicle: str,
        *,
        flush_s: float = FLUSH_S,
        retry_s: float = RETRY_S,
        rotate_s: float | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not 0 < flush_s <= 1.0:
            raise ValueError(f"recorder: flush_s must be in (0, 1] s, got {flush_s}")
        if retry_s <= 0 or (rotate_s is not None and rotate_s <= 0):
            raise ValueError(f"recorder: retry_s and rotate_s must be > 0 ({retry_s}, {rotate_s})")
        self.path, self.info, self.vehicle = path, info, vehicle
        self.flush_s, self.retry_s, self.rotate_s = flush_s, retry_s, rotate_s
        self.clock = clock
        self.writer: FlightLogWriter | None = None
        self.part = -1  # index of the last part opened (or tried)
        self.files: list[Path] = []  # parts opened
        self.written = 0  # samples stored (flushed or in the open chunk)
        self.unwritten = 0  # samples that could not be stored
        self.failures = 0  # files abandoned or not creatable
        self._pending = 0  # samples of the open chunk (lost if its flush fails)
        self._next_flush = 0.0
        self._next_try = 0.0
        self._opened_at = 0.0
        self._open()

    def _open(self) -> None:
        now = self.clock()
        self.part += 1
        path = part_path(self.path, self.part)
        try:
            self.writer = FlightLogWriter(path, self.info(), vehicle=self.vehicle)
        except (FlightLogError, OSError) as exc:
            self._failed(f"cannot create {path}: {exc}", now)
            return
        self.files.append(path)
        self._opened_at, self._next_flush = now, now + self.flush_s
        if self.part:
            log.info("recording into %s", path)

    def _failed(self, why: str, now: float) -> None:
        """Abandon the current file (its unflushed samples are counted ``unwritten``)."""
        self.failures += 1
        lost, self._pending = self._pending, 0
        self.written -= lost
        self.unwritten += lost
        w, self.writer = self.writer, None
        if w is not None:
            w.abandon()
        self._next_try = now + self.retry_s
        log.error("recorder: %s; %d samples not written so far; next file in %.0f s",
                  why.replace("\n", " "), self.unwritten, self.retry_s)  # fmt: skip

    def write(self, suffix: str, kind: str, payload: bytes, log_ns: int, pub_ns: int) -> None:
        """Store one payload (or count it ``unwritten``); flush and rotate when due."""
        self.poll()
        w = self.writer
        if w is None:
            self.unwritten += 1
            return
        try:
            w.write_payload(suffix, kind, payload, log_ns, pub_ns)
        except OSError as exc:  # a full chunk is written out by the writer itself
            self.unwritten += 1
            self._failed(f"cannot write {w.path}: {exc}", self.clock())
            return
        self.written += 1
        self._pending += 1

    def poll(self) -> None:
        """Flush when due, start the next part when due, retry a new file after a failure."""
        now = self.clock()
        w = self.writer
        if w is None:
            if now >= self._next_try:
                self._open()
            return
        if self.rotate_s is not None and now - self._opened_at >= self.rotate_s:
            self.close()
            self._open()
            return
        if now >= self._next_flush:
            self.flush()

    def flush(self) -> None:
        """Write the open chunk out now."""
        w = self.writer
        if w is None:
            return
        now = self.clock()
        try:
            w.flush()
        except OSError as exc:
            self._failed(f"cannot write {w.path}: {exc}", now)
            return
        self._pending = 0
        self._next_flush = now + self.flush_s

    def close(self) -> None:
        """Finish the current file (summary written)."""
        w = self.writer
        if w is None:
            return
        try:
            w.close()
        except OSError as exc:
            self._failed(f"cannot finish {w.path}: {exc}", self.clock())
            return
        self._pending = 0
        self.writer = None
