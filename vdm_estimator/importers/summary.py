"""What an import took, from where, and what it left out (printed by ``vdmnav import``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class StreamRow:
    """One imported stream: VDMNav suffix, source (topic / message and instance), GPS times."""

    stream: str
    source: str
    count: int
    t_first_ns: int
    t_last_ns: int

    @property
    def span_s(self) -> float:
        return (self.t_last_ns - self.t_first_ns) * 1e-9

    @property
    def rate_hz(self) -> float:
        return (self.count - 1) / self.span_s if self.count > 1 and self.span_s > 0 else 0.0


@dataclass
class ImportSummary:
    """Streams written, sources skipped (with the reason), warnings, and the actuator mapping."""

    streams: list[StreamRow] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    mapping: dict[str, str] = field(default_factory=dict)
    vehicle: str = "unknown"

    def add(self, stream: str, source: str, t_ns: np.ndarray) -> None:
        """Record a stream written from ``source`` at GPS times ``t_ns`` (N,)."""
        if len(t_ns):
            self.streams.append(
                StreamRow(stream, source, len(t_ns), int(np.min(t_ns)), int(np.max(t_ns)))
            )

    def skip(self, source: str, reason: str) -> None:
        self.skipped.append((source, reason))

    def format(self, t0_ns: int | None = None) -> str:
        """A plain-text table (times relative to ``t0_ns``, default the first stream start)."""
        if t0_ns is None:
            t0_ns = min((r.t_first_ns for r in self.streams), default=0)
        lines = [f"vehicle: {self.vehicle}"]
        w = max([len(r.source) for r in self.streams] + [6])
        lines.append(
            f"{'stream':<16} {'source':<{w}} {'rate Hz':>8} {'from s':>8} {'to s':>8} {'count':>8}"
        )
        for r in self.streams:
            a, b = (r.t_first_ns - t0_ns) * 1e-9, (r.t_last_ns - t0_ns) * 1e-9
            lines.append(
                f"{r.stream:<16} {r.source:<{w}} {r.rate_hz:8.1f} {a:8.1f} {b:8.1f} {r.count:8d}"
            )
        if self.mapping:
            lines.append("actuators: " + ", ".join(f"{k} = {v}" for k, v in self.mapping.items()))
        for src, why in self.skipped:
            lines.append(f"skipped {src}: {why}")
        for text in self.warnings:
            lines.append(f"warning: {text}")
        return "\n".join(lines)
