"""GNSS outage gate and sample routing of the ingest service (pure logic, no I/O)."""

from __future__ import annotations

from dataclasses import dataclass

from shared import keys
from shared.messages import GnssOutageCommand

NS_PER_S = 1_000_000_000

# What a replay republishes from a flight log (everything else, e.g. recorded solutions or
# status, is skipped and counted).
REPLAYED_SUFFIXES = frozenset((*keys.ALL_SENSOR_SUFFIXES, keys.REFERENCE_TRUTH, keys.CC))
REFERENCE_OF = {keys.GNSS_POS: keys.REFERENCE_GNSS_POS, keys.GNSS_VEL: keys.REFERENCE_GNSS_VEL}


@dataclass
class OutageGate:
    """Withholds GNSS from navigation between a start command and its end.

    Times are flight (GPS) time [ns]: the gate's clock is the stamp of the latest sample
    routed, so ``duration_s`` counts flight seconds at any replay speed."""

    active: bool = False
    from_ns: int = 0  # a scheduled outage withholds from this flight time on
    until_ns: int | None = None  # None: until cleared
    now_ns: int = 0
    started: int = 0

    def command(self, cmd: GnssOutageCommand) -> None:
        """Apply a start (``active``, ``duration_s`` > 0 or 0 = until cleared, from
        ``start_t_ns`` or now) or stop command. A start time already past counts from now."""
        if cmd.active:
            if cmd.duration_s < 0:
                raise ValueError(f"gnss_outage.duration_s must be >= 0, got {cmd.duration_s}")
            if cmd.start_t_ns < 0:
                raise ValueError(f"gnss_outage.start_t_ns must be >= 0, got {cmd.start_t_ns}")
            self.active = True
            self.started += 1
            self.from_ns = max(self.now_ns, cmd.start_t_ns)
            self.until_ns = (
                self.from_ns + round(cmd.duration_s * NS_PER_S) if cmd.duration_s > 0 else None
            )
        else:
            self.active, self.from_ns, self.until_ns = False, 0, None

    @property
    def withholding(self) -> bool:
        """Whether GNSS at the gate's clock is withheld (a scheduled start not yet reached is
        not)."""
        return self.active and self.now_ns >= self.from_ns

    def withhold(self, t_ns: int) -> bool:
        """Advance the clock to ``t_ns`` and tell whether GNSS at ``t_ns`` is withheld."""
        self.now_ns = max(self.now_ns, t_ns)
        if self.active and self.until_ns is not None and t_ns >= self.until_ns:
            self.active, self.from_ns, self.until_ns = False, 0, None
        return self.active and t_ns >= self.from_ns


def route(suffix: str, t_ns: int, gate: OutageGate) -> tuple[str, ...]:
    """Suffixes a sample is published on: GNSS always goes to its reference key and, unless
    the gate withholds it, to the navigation key; other samples go to their own key."""
    ref = REFERENCE_OF.get(suffix)
    if ref is None:
        gate.withhold(t_ns)
        return (suffix,)
    return (ref,) if gate.withhold(t_ns) else (ref, suffix)
