"""Change indication: a short seeded replay against a committed CSV of state and variance
(2 Hz).

Regenerate after an intended numerical change with ``GIINAV_UPDATE_GOLDEN=1 pytest
tests/giinav/test_golden.py`` and review the diff.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vdm_estimator.giinav import GiiNav, GiiNavConfig, ImuNoise
from vdm_estimator.giinav.testing import SensorSim, generate, manoeuvring_profile, sensor_events

from .helpers import LEVER, LLA0

GOLDEN = Path(__file__).parent / "data" / "golden_replay.csv"
HEADER = "t_s,lat,lon,h,vN,vE,vD,q0,q1,q2,q3,bax,bay,baz,bgx,bgy,bgz," + ",".join(
    f"P{i}" for i in range(15)
)


def _replay() -> np.ndarray:
    truth = generate(manoeuvring_profile(20.0, seed=9), 20.0, LLA0, lever_gnss=LEVER)
    imu = ImuNoise.low_cost_mems()
    ev, _, _ = sensor_events(truth, imu, SensorSim(seed=9, gnss_latency_s=0.1))
    nav = GiiNav(GiiNavConfig(imu=imu, lever_gnss=tuple(LEVER)))
    nav.initialise(int(truth.t_ns[0]), truth.lla[0], truth.v_n[0], truth.q_nb[0])
    rows = []
    n = 0
    for e in ev:
        if e.kind == "imu":
            assert e.b is not None
            nav.process_imu(e.t_ns, e.a, e.b)
            n += 1
            if n % 50 == 0:
                s = nav.solution()
                t = (s.t_ns - truth.t_ns[0]) * 1e-9
                rows.append(
                    np.concatenate(
                        [[t], s.lla, s.v_n, s.q_nb, s.bias_f, s.bias_w, np.diag(s.covariance)]
                    )
                )
        elif e.kind == "gnss_pos":
            assert e.b is not None
            nav.process_gnss_pos(e.t_ns, e.a, e.b)
        elif e.kind == "gnss_vel":
            assert e.b is not None
            nav.process_gnss_vel(e.t_ns, e.a, e.b)
    return np.array(rows)


def test_replay_matches_golden() -> None:
    out = _replay()
    if os.environ.get("GIINAV_UPDATE_GOLDEN") == "1":
        GOLDEN.parent.mkdir(exist_ok=True)
        np.savetxt(GOLDEN, out, delimiter=",", header=HEADER, comments="", fmt="%.12e")
    assert GOLDEN.exists(), f"{GOLDEN} missing: run with GIINAV_UPDATE_GOLDEN=1"
    ref = np.loadtxt(GOLDEN, delimiter=",", skiprows=1)
    assert ref.shape == out.shape
    assert np.allclose(out, ref, rtol=1e-8, atol=1e-12)
