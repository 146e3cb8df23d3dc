"""The VDM's baro offset is aligned to the baro at the hand-over (``core/initialise.py``).

A pressure altitude differs from the ellipsoidal height by the geoid and the day's QNH (tens
of metres); with the offset started at 0 +- 10 m such a baro fell outside the gate for the
whole flight and was never fused.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from shared.messages import Baro, Message
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.initialise import initial_state
from vdm_estimator.navigate import run_navigation
from vdm_estimator.outages import outage_windows_ns
from vdm_estimator.platforms import load_platform
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

NS = 1e9
OFFSET_M = 80.0  # a pressure altitude 80 m above the ellipsoid (geoid + QNH)


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("baro") / "short.mcap"
    write_flight(simulate("short", SimSettings(seed=3)), path)
    return path


def _offset(messages: Iterable[tuple[str, int, Message]]) -> Iterator[tuple[str, int, Message]]:
    for suffix, t, msg in messages:
        if isinstance(msg, Baro):
            msg = dataclasses.replace(msg, h_m=msg.h_m + OFFSET_M)
        yield suffix, t, msg


class _Nav:
    """A conventional solution as GiiNav hands it over (15x15 covariance)."""

    def __init__(self) -> None:
        self.t_ns = 0
        self.lla = np.array([0.8, 0.2, 500.0])
        self.v_n = np.array([25.0, 0.0, 0.0])
        self.q_nb = np.array([1.0, 0.0, 0.0, 0.0])
        self.bias_f = np.zeros(3)
        self.bias_w = np.zeros(3)
        rng = np.random.default_rng(1)
        a = rng.normal(size=(15, 15)) * 0.1
        self.covariance = a @ a.T + np.eye(15) * 0.01
        self.wind_n = None
        self.wind_cov = None


def test_alignment_is_the_covariance_of_the_difference() -> None:
    # Given the conventional solution at 500 m and a baro reading 580.5 m
    cfg = load_platform_config("tp2")
    platform = load_platform(cfg, reduced=False)
    L, d = platform.layout, platform.down_dx
    u = np.zeros(platform.n_u)
    # When the filter is initialised with and without it
    x, P = initial_state(platform, _Nav(), u, baro_h=580.5)
    x0, P0 = initial_state(platform, _Nav(), u)
    # Then the offset is the difference, its error the down error plus the baro's noise
    sb = L.sdx("baro_bias").start
    sigma = float(np.ravel(cfg.sensors["baro"].noise["sigma_m"])[0])
    assert x[L.sx("baro_bias")][0] == pytest.approx(80.5)
    assert P[sb, sb] == pytest.approx(P[d, d] + sigma**2)
    others = [i for i in range(P.shape[0]) if i != sb]
    np.testing.assert_allclose(P[sb, others], P[d, others])
    np.testing.assert_allclose(P, P.T)
    assert np.linalg.eigvalsh(P).min() > 0.0
    # and without a reading it starts at zero with the configured sigma, uncorrelated
    assert x0[L.sx("baro_bias")][0] == 0.0 and P0[sb, others] == pytest.approx(0.0)
    assert P0[sb, sb] == pytest.approx(10.0**2)


def test_offset_baro_is_fused_and_holds_the_height(flight: Path) -> None:
    # Given the short flight with its baro 80 m above the ellipsoidal height and a 20-s outage
    log = read_flight(flight)
    cfg = load_platform_config("tp2")
    outages = outage_windows_ns(log.info.t0_ns, [(45.0, 20.0)])
    # When it navigates
    raw = run_navigation(_offset(log.messages()), cfg, outages)
    # Then the baro is fused (not gated out for the flight) ...
    st = raw["stats_full"]["baro"]
    assert st["received"] > 500
    assert st["rejected"] < 0.02 * st["received"]
    # ... and the height through the outage stays within metres of the truth
    truth = log.arrays(keys.REFERENCE_TRUTH)
    tt = np.asarray(truth["t_ns"])
    t = raw["t_ns"]
    inside = (t >= outages[0][0]) & (t < outages[0][1])
    idx = np.searchsorted(tt, t[inside]).clip(0, len(tt) - 1)
    dh = raw["lla"][inside, 2] - np.asarray(truth["lla"])[idx, 2]
    assert np.abs(dh).max() < 5.0
