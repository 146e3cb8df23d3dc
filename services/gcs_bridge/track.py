"""Local frame and horizontal error of navigation solutions against the reference (no I/O).

Positions are NED metres relative to the first reference sample (``shared.earth.lla_to_ned``),
or ENU (``[E, N, -D]``) when asked. Errors are taken against the reference linearly
interpolated at the solution's stamp; a solution newer than the latest reference waits (up to
``max_pending``) until the reference passes it.
"""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from shared.earth import lla_to_ned

Vec = npt.NDArray[np.float64]
FRAMES = ("ned", "enu")


def to_frame(ned: Vec, frame: str) -> Vec:
    """NED [m] -> the display frame (``ned`` or ``enu``), shape (3,)."""
    if frame == "ned":
        return ned
    if frame == "enu":
        return np.array([ned[1], ned[0], -ned[2]])
    raise ValueError(f"unknown frame {frame!r}, expected one of {FRAMES}")


@dataclass(frozen=True)
class ErrorSample:
    """Error of one solution at ``t_ns``: horizontal and vertical [m], solution position (NED,
    m) and the solution's own horizontal 1-sigma [m]."""

    t_ns: int
    horizontal_m: float
    vertical_m: float
    ned: Vec
    sigma_h_m: float


@dataclass
class ReferenceTrack:
    """Reference positions (NED about the first sample) kept for ``keep_s`` seconds."""

    keep_s: float = 120.0
    origin: Vec | None = None
    times: list[int] = field(default_factory=list)
    ned: list[Vec] = field(default_factory=list)

    def add(self, t_ns: int, lla: Vec) -> Vec:
        """Append a reference sample (time-ordered; older ones are ignored); returns its NED."""
        if self.origin is None:
            self.origin = np.asarray(lla, dtype=float)
        p = lla_to_ned(np.asarray(lla, dtype=float), self.origin)
        if self.times and t_ns <= self.times[-1]:
            return p
        self.times.append(t_ns)
        self.ned.append(p)
        cut = bisect.bisect_left(self.times, t_ns - int(self.keep_s * 1e9))
        if cut > 0:
            del self.times[:cut], self.ned[:cut]
        return p

    def at(self, t_ns: int) -> Vec | None:
        """Reference NED interpolated at ``t_ns``; None when outside the kept span."""
        i = bisect.bisect_left(self.times, t_ns)
        if i < len(self.times) and self.times[i] == t_ns:
            return self.ned[i]
        if i == 0 or i == len(self.times):
            return None
        t0, t1 = self.times[i - 1], self.times[i]
        w = (t_ns - t0) / (t1 - t0)
        return (1.0 - w) * self.ned[i - 1] + w * self.ned[i]

    @property
    def latest_ns(self) -> int:
        """Stamp of the newest reference sample (-1 if none)."""
        return self.times[-1] if self.times else -1


@dataclass
class SolutionTrack:
    """Solutions of one source waiting for the reference, and their errors."""

    max_pending: int = 1000
    pending: deque[tuple[int, Vec, float]] = field(default_factory=deque)
    dropped: int = 0

    def add(
        self, t_ns: int, lla: Vec, ref: ReferenceTrack, sigma_h_m: float = 0.0
    ) -> list[ErrorSample]:
        """Queue a solution and return every error now computable."""
        if len(self.pending) >= self.max_pending:
            self.pending.popleft()
            self.dropped += 1
        self.pending.append((t_ns, np.asarray(lla, dtype=float), sigma_h_m))
        return self.flush(ref)

    def flush(self, ref: ReferenceTrack) -> list[ErrorSample]:
        """Errors of the pending solutions the reference now covers (older ones are dropped)."""
        out: list[ErrorSample] = []
        while self.pending and ref.origin is not None and self.pending[0][0] <= ref.latest_ns:
            t, lla, sig = self.pending.popleft()
            r = ref.at(t)
            if r is None:
                self.dropped += 1
                continue
            p = lla_to_ned(lla, ref.origin)
            d = p - r
            out.append(ErrorSample(t, float(np.hypot(d[0], d[1])), float(abs(d[2])), p, sig))
        return out
