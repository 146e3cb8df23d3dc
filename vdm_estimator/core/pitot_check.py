"""Pitot scale check: the wind and the pitot's scale factor from GNSS velocity alone.

The VDM cannot tell a pitot that reads a few per cent high from a wind error: its gust states
(Gauss-Markov, 0.8 m/s, 8 s) follow the rotating error a scale factor makes in a turn, and the
drag and thrust coefficients absorb the rest (measured: a 3 m/s bias on the 90-s test flight
left the pitot NIS at 0.50 against 0.47 unbiased; a scale state inside the VDM converged to
-0.3 % on a flight whose pitot read 3.7 % low). A slowly varying wind is what makes the factor
observable, the assumption of PX4's airspeed-selector wind estimator and of ArduPilot's
ARSPD_AUTOCAL; this module is that idea as a small filter the integrity monitor runs beside
the VDM, independent of it:

    state      x = [w_N, w_E, k]     (horizontal wind [m/s], pitot scale-factor error [-])
    process    w random walk ``wind_rw`` [m/s/sqrt(s)], k random walk ``scale_rw`` [1/sqrt(s)]
    measure    TAS_pitot = (1 + k) * c * sqrt((v_N - w_N)^2 + (v_E - w_E)^2 + v_D^2)

with ``v`` the latest GNSS velocity (antenna, NED; at most ``max_age_s`` old) and
``c = cos(alpha) cos(beta)`` the share of the airspeed along body x, where the pitot points
(from the VDM's attitude, velocity and wind: :meth:`PitotCheck.set_axial`; 1 until given; on
the delta wing it goes down to 0.945, a -5.5 % scale error had it been left out).

Gusts are the measurement's main error and they are correlated over ``L / V`` (Dryden length
``gust_length_m`` 200 m: 8-9 s at 23 m/s). At most one update per ``every_s`` is made and the
gust variance ``gust_sigma^2`` in its noise is multiplied by ``(1 + rho) / (1 - rho)``,
``rho = exp(-dt V / L)``, so that a minute of correlated samples carries no more information
than its independent part (measured: with white gusts, 1 m/s, the filter locked onto k -0.23
with sigma 0.01 after a turn on rtf15 seed 2 and gated the right answer out; with the factor it
holds k -0.045 +- 0.009 against the true -0.037). An update whose NIS exceeds ``gate_nis`` is
skipped. The factor is *faulty* when it is beyond the limit by more than ``n_sigma`` of its
sigmas, ``|k| - limit > n_sigma * sigma_k`` (a one-sided test of "the error exceeds the limit",
advisory flag ``pitot_scale``); the limit 0.06 is 3 sigma of a 2 % pitot. The pitot is
*validated* (:meth:`PitotCheck.validated`, the VDM fuses it only then) once ``sigma_k`` is down
to ``admit_sigma`` and ``|k|`` is inside the limit: fused from the start, a 3 m/s bias had been
absorbed by the wind and the coefficients before any flag could be raised, and withholding it
from the flag on left them wrong (off13 seed 0, 2-min outage: 181 m fused throughout, 172 m
withheld from the flag, 86 m without a pitot).

Units SI; times in ns (the filter's clock). The check never changes the VDM's state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vdm_estimator.core.model import Arr

NS = 1_000_000_000


@dataclass(frozen=True)
class PitotCheckConfig:
    """Constants of :class:`PitotCheck` (chosen; the module docstring says what each does)."""

    wind_sigma0: float = 5.0  # [m/s] initial wind 1-sigma
    scale_sigma0: float = 0.1  # [-] initial scale 1-sigma
    wind_rw: float = 0.05  # [m/s/sqrt(s)] the mean wind's random walk (filter.wind_model)
    scale_rw: float = 1.0e-5  # [1/sqrt(s)]
    gust_sigma: float = 1.5  # [m/s] gusts as measurement noise (light 1.06 - moderate 2.12)
    gust_length_m: float = 200.0  # [m] their correlation length (Dryden, low altitude)
    every_s: float = 1.0  # at most one update per second (gusts are correlated)
    max_age_s: float = 0.3  # GNSS velocity older than this is not used
    gate_nis: float = 16.0  # skip an update beyond this NIS (1 dof; 4 sigma)
    min_airspeed: float = 5.0  # [m/s] below: on the ground or stalled, no update
    limit: float = 0.06  # [-] |k| beyond this (and n_sigma sigmas) is a fault
    n_sigma: float = 2.0
    admit_sigma: float = 0.025  # [-] validated once sigma_k is below this and |k| <= limit


def _correlated(dt: float, tau: float) -> float:
    """Variance factor of one sample of a Gauss-Markov gust (time constant ``tau`` [s]) taken
    every ``dt`` [s]: (1 + rho) / (1 - rho), rho = exp(-dt / tau), the inverse share of one
    sample's information left once its neighbours' correlation is counted (16 at dt 1 s, tau
    8 s; 1 for independent samples)."""
    rho = math.exp(-max(dt, 1e-3) / max(tau, 1e-3))
    return (1.0 + rho) / (1.0 - rho)


class PitotCheck:
    """Independent 3-state EKF of the wind and the pitot scale factor (module docstring)."""

    def __init__(self, cfg: PitotCheckConfig | None = None) -> None:
        self.cfg = cfg or PitotCheckConfig()
        c = self.cfg
        self.x = np.zeros(3)
        self.P = np.diag([c.wind_sigma0**2, c.wind_sigma0**2, c.scale_sigma0**2])
        self._v: tuple[int, float, float, float] | None = None  # t_ns, v_N, v_E, v_D
        self._t: int | None = None  # time of the state
        self.started = False
        self.n_updates = 0
        self.axial = 1.0  # cos(alpha) cos(beta)

    # ------------------------------------------------------------------ inputs
    def on_gnss_velocity(self, t_ns: int, v_n: Arr) -> None:
        """A GNSS velocity fix (NED, m/s)."""
        self._v = (t_ns, float(v_n[0]), float(v_n[1]), float(v_n[2]))

    def set_axial(self, c: float) -> None:
        """The share cos(alpha) cos(beta) of the airspeed along body x (clipped to [0.8, 1])."""
        if math.isfinite(c):
            self.axial = min(1.0, max(0.8, c))

    def on_airspeed(self, t_ns: int, tas: float, sigma: float) -> None:
        """A pitot true-airspeed sample [m/s] with its 1-sigma [m/s]."""
        c = self.cfg
        v = self._v
        if v is None or abs(t_ns - v[0]) > c.max_age_s * NS or not math.isfinite(tas):
            return
        if self._t is not None and t_ns - self._t < c.every_s * NS:
            return
        a_n, a_e = v[1] - self.x[0], v[2] - self.x[1]
        Va = math.sqrt(a_n * a_n + a_e * a_e + v[3] * v[3])  # air-relative speed
        speed, k, ax = self.axial * Va, self.x[2], self.axial  # its body-x share: the pitot's
        if speed < c.min_airspeed:
            return
        if not self.started:  # the first sample sets the wind along the track
            self.x[:2] = [v[1] - tas * v[1] / speed, v[2] - tas * v[2] / speed]
            self._t, self.started = t_ns, True
            return
        dt = (t_ns - (self._t or t_ns)) / NS
        self._predict(dt)
        self._t = t_ns
        y = tas - (1.0 + k) * speed
        H = np.array([-(1.0 + k) * ax * a_n / Va, -(1.0 + k) * ax * a_e / Va, speed])
        R = sigma * sigma + c.gust_sigma * c.gust_sigma * _correlated(dt, c.gust_length_m / Va)
        PH = self.P @ H
        S = float(H @ PH) + R
        if y * y / S > c.gate_nis:
            return
        K = PH / S
        self.x += K * y
        IKH = np.eye(3) - np.outer(K, H)
        self.P = IKH @ self.P @ IKH.T + R * np.outer(K, K)  # Joseph form
        self.n_updates += 1

    def _predict(self, dt: float) -> None:
        """Random walks of the wind and the scale factor over ``dt`` [s] (the state does not
        move: only ``P`` grows)."""
        c = self.cfg
        self.P[0, 0] += c.wind_rw * c.wind_rw * dt
        self.P[1, 1] += c.wind_rw * c.wind_rw * dt
        self.P[2, 2] += c.scale_rw * c.scale_rw * dt

    # ------------------------------------------------------------------ outputs
    @property
    def scale(self) -> float:
        """Estimated scale-factor error k (pitot = (1 + k) x true airspeed)."""
        return float(self.x[2])

    @property
    def scale_sigma(self) -> float:
        return math.sqrt(max(float(self.P[2, 2]), 0.0))

    def faulty(self) -> bool:
        """|k| beyond the limit by more than ``n_sigma`` sigmas."""
        c = self.cfg
        return self.started and abs(self.scale) - c.limit > c.n_sigma * self.scale_sigma

    def validated(self) -> bool:
        """The scale is known (``sigma_k <= admit_sigma``) and inside the limit: the pitot may
        be fused (PX4's ``airspeed_validated``: an airspeed is used once it has passed its
        checks, not until it fails them)."""
        c = self.cfg
        return self.started and self.scale_sigma <= c.admit_sigma and abs(self.scale) <= c.limit

    # ------------------------------------------------------------------ rollback
    def snapshot(self) -> tuple[object, ...]:
        return (self.x.copy(), self.P.copy(), self._v, self._t, self.started, self.n_updates,
                self.axial)  # fmt: skip

    def restore(self, snap: tuple[object, ...]) -> None:
        x, P, self._v, self._t, self.started, self.n_updates, self.axial = snap  # type: ignore[assignment]
        self.x, self.P = np.array(x), np.array(P)
