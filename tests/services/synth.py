"""Synthetic sample streams for the service tests."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from shared import keys
from shared.earth import ned_to_lla
from shared.messages import GnssPos, GnssVel, ImuSample, Message, NavSolution, Reference

T0 = 1_400_000_000 * 10**9


def flight(
    duration_s: float, imu_hz: int = 100, gnss_hz: int = 10
) -> Iterator[tuple[str, int, Message]]:
    """IMU at ``imu_hz``, GNSS pos/vel and reference at ``gnss_hz``; (suffix, log ns, msg)."""
    n = int(duration_s * imu_hz)
    every = imu_hz // gnss_hz
    for i in range(1, n + 1):
        t = T0 + i * 10**9 // imu_hz
        yield keys.IMU, t, ImuSample(t, "synth", (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), 1 / imu_hz)
        if i % every == 0:
            lla = (0.8, 0.1, 100.0 + i * 0.01)
            yield keys.GNSS_POS, t, GnssPos(t, "synth", lla, (1.0, 1.0, 2.0))
            yield keys.GNSS_VEL, t, GnssVel(t, "synth", (20.0, 0.0, 0.0), (0.1, 0.1, 0.1))
            ref = Reference(
                t,
                "synth",
                lla,
                (20.0, 0.0, 0.0),
                (1.0, 0.0, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                (0.5, 0.0, 0.0, 0.0),
            )
            yield keys.REFERENCE_TRUTH, t, ref


ORIGIN = np.array([0.8, 0.1, 300.0])


def lla(ned: list[float]) -> tuple[float, float, float]:
    """LLA of a NED offset from the test origin."""
    v = ned_to_lla(np.array(ned, dtype=float), ORIGIN)
    return (float(v[0]), float(v[1]), float(v[2]))


def nav(t: int, ned: list[float], source: str) -> NavSolution:
    """A navigation solution at a NED point."""
    z = (0.0, 0.0, 0.0)
    return NavSolution(
        t, source, lla(ned), z, (1.0, 0.0, 0.0, 0.0), (2.0, 2.0, 3.0), z, z, z, 30, "nav"
    )


def ref(t: int, ned: list[float]) -> Reference:
    """A reference sample at a NED point."""
    z = (0.0, 0.0, 0.0)
    return Reference(t, "truth", lla(ned), (20.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), z, z, (0.5,))
