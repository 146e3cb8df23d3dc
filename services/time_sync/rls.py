"""Autopilot-clock -> GPS-time model by recursive least squares with outlier rejection.

Model (affine clock), with the first accepted pair as reference::

    t_gps = t_gps_ref + offset + (1 + scale) * (t_ap - t_ap_ref)

Unknowns ``theta = [offset (s), scale (-)]`` are estimated from each clock pair by exponentially
weighted RLS on ``z = (t_gps - t_gps_ref) - (t_ap - t_ap_ref) = offset + scale * dx`` (seconds),
regressor ``h = [1, dx]``, ``dx = (t_ap - t_ap_ref)`` in seconds:

    S = h P h^T + R,   K = P h^T / S,   theta += K (z - h theta),   P = (P - K h P) / lambda

A pair whose innovation exceeds ``gate_sigma * sqrt(S)`` (after ``warmup`` accepted pairs) is
rejected; ``reset_after`` consecutive rejections restart the model (a clock jump or reboot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

NS = 1_000_000_000


@dataclass
class ClockModel:
    """RLS estimate of bias and scale between autopilot time and GPS time.

    Parameters are the measurement jitter ``sigma_s`` [s] (1-sigma), the forgetting factor
    ``forget`` (1 = none), the rejection gate in sigmas, the warm-up count before gating and the
    consecutive-rejection count that resets the model."""

    sigma_s: float = 1e-3
    forget: float = 0.9995
    gate_sigma: float = 5.0
    warmup: int = 5
    reset_after: int = 20
    t_ap_ref: int = 0
    t_gps_ref: int = 0
    n: int = 0
    rejected: int = 0
    resets: int = 0
    streak: int = 0
    last_residual_s: float = 0.0
    theta: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    P: npt.NDArray[np.float64] = field(default_factory=lambda: np.diag([1.0, 1e-6]))

    def __post_init__(self) -> None:
        if not (self.sigma_s > 0 and 0 < self.forget <= 1 and self.gate_sigma > 0):
            raise ValueError(
                f"ClockModel: need sigma_s > 0, 0 < forget <= 1, gate_sigma > 0; got "
                f"{self.sigma_s}, {self.forget}, {self.gate_sigma}"
            )

    @property
    def valid(self) -> bool:
        """True once ``max(warmup, 2)`` pairs were accepted (offset and scale observable)."""
        return self.n >= max(self.warmup, 2)

    def _restart(self, t_ap_ns: int, t_gps_ns: int) -> None:
        self.t_ap_ref, self.t_gps_ref = t_ap_ns, t_gps_ns
        self.theta = np.zeros(2)
        # prior: offset known to the first pair's jitter, scale within ~1000 ppm
        self.P = np.diag([self.sigma_s**2, 1e-6])
        self.n, self.streak = 1, 0

    def update(self, t_ap_ns: int, t_gps_ns: int) -> bool:
        """Feed one clock pair; returns whether it was accepted."""
        if self.n == 0:
            self._restart(t_ap_ns, t_gps_ns)
            return True
        dx = (t_ap_ns - self.t_ap_ref) / NS
        z = (t_gps_ns - self.t_gps_ref - (t_ap_ns - self.t_ap_ref)) / NS
        h = np.array([1.0, dx])
        Ph = self.P @ h
        S = float(h @ Ph) + self.sigma_s**2
        r = z - float(h @ self.theta)
        self.last_residual_s = r
        if self.n >= self.warmup and abs(r) > self.gate_sigma * math.sqrt(S):
            self.rejected += 1
            self.streak += 1
            if self.streak >= self.reset_after:
                self.resets += 1
                self._restart(t_ap_ns, t_gps_ns)
            return False
        K = Ph / S
        self.theta = self.theta + K * r
        self.P = (self.P - np.outer(K, Ph)) / self.forget
        self.P = 0.5 * (self.P + self.P.T)
        self.n += 1
        self.streak = 0
        return True

    def to_gps_ns(self, t_ap_ns: int) -> int:
        """Map an autopilot time [ns] to GPS time [ns] (requires :attr:`valid`)."""
        if not self.valid:
            raise ValueError(
                f"ClockModel.to_gps_ns: fewer than {max(self.warmup, 2)} pairs accepted"
            )
        d_ap = t_ap_ns - self.t_ap_ref
        corr = self.theta[0] + self.theta[1] * d_ap / NS
        return self.t_gps_ref + d_ap + round(corr * NS)

    @property
    def offset_s(self) -> float:
        """Estimated offset [s] at the reference pair."""
        return float(self.theta[0])

    @property
    def scale_ppm(self) -> float:
        """Estimated scale error [ppm] (GPS seconds per autopilot second minus one)."""
        return float(self.theta[1] * 1e6)

    def sigma(self) -> tuple[float, float]:
        """1-sigma of (offset [s], scale [ppm]) from the RLS covariance."""
        return math.sqrt(max(self.P[0, 0], 0.0)), 1e6 * math.sqrt(max(self.P[1, 1], 0.0))
