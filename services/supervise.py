"""Restart policy of ``vdmnav up``'s children (what systemd's ``Restart=on-failure``,
``RestartSec=`` and ``StartLimitBurst=`` / ``StartLimitIntervalSec=`` do for the units).

A child that exits while the graph runs is restarted after a back-off that doubles from
``first_delay_s`` to ``max_delay_s`` (reset once the child has run ``stable_s`` without dying);
a child that dies ``burst`` times within ``interval_s`` is given up on, and ``up`` fails with a
message naming it. Times are monotonic seconds, passed in (no clock read here).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class RestartPolicy:
    """Back-off and start limit of a supervised child."""

    first_delay_s: float = 0.5
    max_delay_s: float = 8.0
    burst: int = 5
    interval_s: float = 60.0
    stable_s: float = 30.0

    def __post_init__(self) -> None:
        if not 0 < self.first_delay_s <= self.max_delay_s:
            raise ValueError(f"restart policy: need 0 < first_delay_s <= max_delay_s: {self}")
        if self.burst < 1 or self.interval_s <= 0 or self.stable_s <= 0:
            raise ValueError(f"restart policy: burst >= 1, interval_s, stable_s > 0: {self}")


@dataclass
class ChildRecord:
    """The deaths and back-off of one child."""

    started_s: float
    deaths: list[float] = field(default_factory=list)
    delay_s: float = 0.0


class GiveUp(RuntimeError):  # noqa: N818 (not an error of the code: a decision)
    """A child died too often: the graph cannot keep running."""


class RestartBook:
    """Decides, for each death of a child, when to restart it (or that it is given up)."""

    def __init__(self, policy: RestartPolicy | None = None) -> None:
        self.policy = policy or RestartPolicy()
        self.children: dict[str, ChildRecord] = {}
        self.restarts: dict[str, int] = {}

    def started(self, name: str, now_s: float) -> None:
        """A child (re)started at ``now_s``."""
        rec = self.children.setdefault(name, ChildRecord(now_s))
        rec.started_s = now_s

    def died(self, name: str, code: int, now_s: float) -> float:
        """A child died with ``code`` at ``now_s``: the delay [s] before restarting it.
        Raises :class:`GiveUp` when it died ``burst`` times within ``interval_s``."""
        p = self.policy
        rec = self.children.setdefault(name, ChildRecord(now_s))
        if now_s - rec.started_s >= p.stable_s:
            rec.delay_s = 0.0  # it ran well: back-off starts over
        rec.deaths = [t for t in rec.deaths if now_s - t < p.interval_s] + [now_s]
        if len(rec.deaths) >= p.burst:
            raise GiveUp(
                f"{name} died {len(rec.deaths)} times within {p.interval_s:g} s "
                f"(last exit code {code}): giving up"
            )
        rec.delay_s = p.first_delay_s if rec.delay_s == 0 else min(2 * rec.delay_s, p.max_delay_s)
        self.restarts[name] = self.restarts.get(name, 0) + 1
        return rec.delay_s
