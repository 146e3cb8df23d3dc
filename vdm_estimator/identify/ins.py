"""Conventional INS/GNSS navigation source for identification (GiiNav, no reference needed).

Replays the flight's IMU and GNSS through :class:`vdm_estimator.giinav.navigator.GiiNav` (the
lever arm GNSS-IMU from the platform config) and records velocity, attitude and the estimated
IMU biases every ``every`` IMU samples once aligned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared import keys
from shared.flightlog import FlightLog
from shared.messages import GnssPos, GnssVel, ImuSample
from shared.progress import ProgressFactory, silent
from vdm_estimator.config import PlatformConfig
from vdm_estimator.sensor_sigma import GnssSigmas

Arr = npt.NDArray[np.float64]


@dataclass
class InsTrack:
    """GiiNav track: t_ns (K,), v_n (K, 3), q_nb (K, 4), bias_f (K, 3), bias_w (K, 3)."""

    t_ns: npt.NDArray[np.int64]
    v_n: Arr
    q_nb: Arr
    bias_f: Arr
    bias_w: Arr


def giinav_track(
    log: FlightLog, cfg: PlatformConfig, every: int = 2, progress: ProgressFactory | None = None
) -> InsTrack:
    """Run GiiNav over the log (IMU, GNSS position and velocity; GNSS sigmas by the rule of
    :mod:`vdm_estimator.sensor_sigma`) and record its solution; ``progress`` makes the
    progress report of the pass."""
    from vdm_estimator.giinav.config import GiiNavConfig
    from vdm_estimator.giinav.navigator import GiiNav

    sig = GnssSigmas(cfg)
    lever = tuple(g - i for g, i in zip(cfg.r_bG, cfg.r_bI, strict=True))
    gii = GiiNav(GiiNavConfig(lever_gnss=lever))  # type: ignore[arg-type]
    rows: list[tuple[int, Arr, Arr, Arr, Arr]] = []
    n = 0
    last = -1
    with (progress or silent)("identify: GiiNav", log.info.duration_s) as bar:
        at = bar.callback(log.info.t0_ns)
        for _, _, msg in log.messages([keys.IMU, keys.GNSS_POS, keys.GNSS_VEL]):
            if at is not None:
                at(msg.t_ns)
            if isinstance(msg, ImuSample):
                if msg.t_ns <= last:
                    continue
                last = msg.t_ns
                gii.process_imu(msg.t_ns, np.array(msg.f_b), np.array(msg.omega_b))
                n += 1
                if gii.aligned and n % every == 0:
                    s = gii.solution()
                    rows.append((msg.t_ns, s.v_n, s.q_nb, s.bias_f, s.bias_w))
            elif isinstance(msg, GnssPos):
                gii.process_gnss_pos(msg.t_ns, np.array(msg.lla), sig.position(msg.sigma_ned))
            elif isinstance(msg, GnssVel):
                gii.process_gnss_vel(msg.t_ns, np.array(msg.v_n), sig.velocity(msg.sigma_n))
    if len(rows) < 2:
        return InsTrack(np.zeros(0, np.int64), *(np.zeros((0, k)) for k in (3, 4, 3, 3)))
    t, v, q, bf, bw = zip(*rows, strict=True)
    return InsTrack(np.array(t, np.int64), np.array(v), np.array(q), np.array(bf), np.array(bw))
