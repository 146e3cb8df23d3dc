"""GNSS outage spans: parsing ``START:DURATION`` and windows in GPS time.

A span is ``(start_s, duration_s)`` after a flight's ``t0_ns`` (as ``FlightInfo.outages``); a
window is ``[start_ns, end_ns)`` in GPS ns.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterable, Sequence


def parse_outage(text: str) -> tuple[float, float]:
    """argparse type: ``START:DURATION`` [s after the flight start] -> (start, duration)."""
    try:
        a, b = (float(x) for x in text.split(":"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--outage {text!r}: expected START:DURATION") from exc
    if not (math.isfinite(a) and math.isfinite(b) and a >= 0 and b > 0):
        raise argparse.ArgumentTypeError(f"--outage {text!r}: need START >= 0, DURATION > 0")
    return a, b


def check_spans(spans: Iterable[tuple[float, float]], flight_s: float) -> None:
    """Raise ValueError naming a span that ends beyond a flight of ``flight_s`` seconds."""
    for start, dur in spans:
        if start + dur > flight_s + 1e-9:
            raise ValueError(
                f"--outage {start:g}:{dur:g} ends at {start + dur:g} s, beyond the end of the "
                f"flight ({flight_s:g} s)"
            )


def outage_windows_ns(t0_ns: int, spans: Iterable[tuple[float, float]]) -> list[tuple[int, int]]:
    """``[start_ns, end_ns)`` windows of ``spans`` after ``t0_ns``."""
    return [(t0_ns + round(s * 1e9), t0_ns + round((s + d) * 1e9)) for s, d in spans]


def in_outage(t_ns: int, windows: Sequence[tuple[int, int]]) -> bool:
    """True if ``t_ns`` lies in one of the ``[start, end)`` windows (GPS ns)."""
    return any(a <= t_ns < b for a, b in windows)
