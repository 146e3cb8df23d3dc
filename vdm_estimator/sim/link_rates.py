"""A flight log thinned to the rates a telemetry link carries (issue 14 sec. 3, issue 13 sec. 6).

A real user's log is often telemetry: PX4 or ArduPilot streaming over a radio at 10 Hz IMU,
5 Hz GNSS and a few Hz of servo outputs, not the autopilot's on-board 100-1000 Hz. This module
turns a simulated flight into such a log so that identification and navigation can be measured
on it:

- **IMU**: interval means over consecutive samples until the block spans ``1 / imu_hz`` (the
  means weighted by each sample's ``dt_s``), stamped at the block's last sample, with ``dt_s`` the
  block's span: what a slower IMU integrating over its interval reports (conventions: an
  ``ImuSample`` is the mean over the ``dt_s`` ending at ``t_ns``).
- **GNSS** position and velocity, **commands** (``autopilot/cc/raw`` on the autopilot's clock,
  ``autopilot/cc`` on GPS time): the first sample of every ``1 / rate`` slot of its own clock
  (``t_ap_ns`` for raw commands, ``t_ns`` otherwise), as a link sending the latest value at a
  fixed rate does. Position and velocity share their stamps, so they keep the same epochs.
- Every other stream (truth, baro, airspeed, rpm, clock pairs) is copied unchanged.

A stream whose source rate is not above the asked rate is copied unchanged too.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from shared import keys
from shared.flightlog import FlightLog, FlightLogWriter, read_flight
from shared.messages import ControlCommandRaw, ImuSample, Message

NS = 1_000_000_000


@dataclass(frozen=True)
class LinkRates:
    """Target rates [Hz] of the IMU, the GNSS (position and velocity) and the commands."""

    imu_hz: float
    gnss_hz: float
    cmd_hz: float

    def __post_init__(self) -> None:
        for name in ("imu_hz", "gnss_hz", "cmd_hz"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"LinkRates.{name} must be a positive rate [Hz], got {v!r}")

    @classmethod
    def parse(cls, text: str) -> LinkRates:
        """``"10,5,3"``: IMU, GNSS and command rates [Hz]."""
        parts = text.split(",")
        if len(parts) != 3:
            raise ValueError(f"rates {text!r}: need IMU,GNSS,COMMANDS in Hz, e.g. 10,5,3")
        try:
            imu, gnss, cmd = (float(p) for p in parts)
        except ValueError:
            raise ValueError(f"rates {text!r}: not numbers (IMU,GNSS,COMMANDS in Hz)") from None
        return cls(imu, gnss, cmd)

    def label(self) -> str:
        """``10-5-3hz``: for file and folder names."""
        return "-".join(f"{v:g}" for v in (self.imu_hz, self.gnss_hz, self.cmd_hz)) + "hz"


def stream_rate_hz(log: FlightLog, suffix: str) -> float:
    """Mean rate [Hz] of a stream by its log times (0 with fewer than two samples)."""
    t = log.log_times(suffix)
    if len(t) < 2 or t[-1] <= t[0]:
        return 0.0
    return (len(t) - 1) / ((int(t[-1]) - int(t[0])) / NS)


class _ImuBlocks:
    """Interval means of consecutive IMU samples over ``period_s``."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.block: list[ImuSample] = []
        self.span = 0.0  # sum of the block's dt_s [s]

    def add(self, msg: ImuSample) -> ImuSample | None:
        self.block.append(msg)
        self.span += msg.dt_s
        if self.span < self.period_s - 0.5 * msg.dt_s:
            return None
        span = self.span
        w = np.array([m.dt_s for m in self.block]) / span
        f = w @ np.array([m.f_b for m in self.block])
        om = w @ np.array([m.omega_b for m in self.block])
        self.block, self.span = [], 0.0
        return replace(msg, f_b=_vec3(f), omega_b=_vec3(om), dt_s=span)


def _vec3(a: np.ndarray) -> tuple[float, float, float]:
    return float(a[0]), float(a[1]), float(a[2])


class _Slots:
    """Keeps the first sample of each ``period_ns`` slot of its clock."""

    def __init__(self, period_s: float) -> None:
        self.period_ns = period_s * NS
        self.last = -1

    def keep(self, stamp_ns: int) -> bool:
        slot = math.floor(stamp_ns / self.period_ns)
        if slot <= self.last:
            return False
        self.last = slot
        return True


def _above(log: FlightLog, suffix: str, hz: float) -> bool:
    """Whether the log has ``suffix`` at a rate above ``hz`` (else it is copied unchanged)."""
    return log.count(suffix) > 0 and stream_rate_hz(log, suffix) > 1.01 * hz


def thinned(log: FlightLog, rates: LinkRates) -> Iterator[tuple[str, int, Message]]:
    """(suffix, log_time_ns, message) of ``log`` in log-time order at ``rates`` (module doc)."""
    imu = _ImuBlocks(1.0 / rates.imu_hz) if _above(log, keys.IMU, rates.imu_hz) else None
    slots: dict[str, _Slots] = {}
    for suffix, hz in ((keys.GNSS_POS, rates.gnss_hz), (keys.GNSS_VEL, rates.gnss_hz),
                       (keys.CC_RAW, rates.cmd_hz), (keys.CC, rates.cmd_hz)):  # fmt: skip
        if _above(log, suffix, hz):
            slots[suffix] = _Slots(1.0 / hz)
    for suffix, log_ns, msg in log.messages():
        if suffix == keys.IMU and imu is not None and isinstance(msg, ImuSample):
            out = imu.add(msg)
            if out is not None:
                yield suffix, log_ns, out
        elif suffix in slots:
            stamp = msg.t_ap_ns if isinstance(msg, ControlCommandRaw) else msg.t_ns
            if slots[suffix].keep(stamp):
                yield suffix, log_ns, msg
        else:
            yield suffix, log_ns, msg


def write_thinned(src: str | Path, dst: str | Path, rates: LinkRates) -> dict[str, int]:
    """Write ``src`` thinned to ``rates`` into ``dst`` (the same flight metadata, its
    ``extra`` noting the rates); returns the message count per stream written."""
    log = read_flight(src)
    info = replace(log.info, extra={**log.info.extra, "link_rates_hz": rates.label()})
    counts: dict[str, int] = {}
    with FlightLogWriter(dst, info) as w:
        for suffix, log_ns, msg in thinned(log, rates):
            w.write(suffix, msg, log_ns)
            counts[suffix] = counts.get(suffix, 0) + 1
    return counts
