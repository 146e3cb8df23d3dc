"""Geoid undulation (shared/geoid.py): EGM2008 from the ``geoid`` extra's grid, bilinear.

Reference points: NGA's EGM96 test points (the published check values of its EGM96
interpolation program); EGM2008 differs from EGM96 by under 1 m at these points, while a
flipped or shifted grid would be off by tens of metres."""

from __future__ import annotations

import math

import pytest

from shared import geoid

needs_grid = pytest.mark.skipif(
    geoid.grid_path() is None, reason="the geoid extra is not installed: " + geoid.missing_reason()
)

#: (lat deg, lon deg, EGM96 undulation m): NGA's EGM96 test points
NGA_EGM96 = [
    (38.6281550, 269.7791550, -31.628),
    (-14.6212170, 305.0211140, -2.969),
    (46.8743190, 102.4487290, -43.575),
    (-23.6174460, 133.8747120, 15.871),
    (38.6254730, 359.9995000, 50.066),
    (-0.4667440, 0.0023000, 17.329),
]


def n_at(lat_deg: float, lon_deg: float) -> float:
    n = geoid.undulation(math.radians(lat_deg), math.radians(lon_deg))
    assert n is not None
    return n


@needs_grid
@pytest.mark.parametrize(("lat", "lon", "n96"), NGA_EGM96)
def test_undulation_matches_the_published_points(lat: float, lon: float, n96: float) -> None:
    assert n_at(lat, lon) == pytest.approx(n96, abs=1.0)
    assert n_at(lat, lon - 360.0) == pytest.approx(n_at(lat, lon), abs=1e-9)  # either convention


@needs_grid
def test_extremes_and_poles() -> None:
    assert n_at(4.7, 78.8) < -100.0  # the Indian Ocean low (EGM2008 min -106.6 m)
    assert n_at(-8.4, 147.3) > 80.0  # the New Guinea high (max +85.8 m)
    assert n_at(90.0, 0.0) == pytest.approx(n_at(90.0, 123.0), abs=1e-3)  # one pole value
    assert math.isfinite(n_at(-90.0, 0.0))
    with pytest.raises(ValueError, match="latitude"):
        geoid.undulation(math.radians(91.0), 0.0)


@needs_grid
def test_continuous_across_tiles_and_between_nodes() -> None:
    # 1-degree tile edges: the same value approached from both sides; between nodes the
    # bilinear value lies within its four nodes
    eps = 1e-9
    for lat, lon in ((47.0, 8.5), (46.5, 9.0), (0.0, 0.0)):
        assert n_at(lat + eps, lon) == pytest.approx(n_at(lat - eps, lon), abs=1e-6)
        assert n_at(lat, lon + eps) == pytest.approx(n_at(lat, lon - eps), abs=1e-6)
    step = geoid.STEP_DEG
    lat0, lon0 = 47.0 + 3 * step, 8.0 + 5 * step
    nodes = [n_at(lat0 + a * step, lon0 + b * step) for a in (0, 1) for b in (0, 1)]
    mid = n_at(lat0 + 0.3 * step, lon0 + 0.6 * step)
    assert min(nodes) - 1e-9 <= mid <= max(nodes) + 1e-9


@needs_grid
def test_amsl_and_ellipsoidal_round_trip() -> None:
    lat, lon = math.radians(47.3977), math.radians(8.5456)
    h = geoid.amsl_to_ellipsoidal(290.0, lat, lon)
    assert h == pytest.approx(290.0 + n_at(47.3977, 8.5456))
    assert geoid.ellipsoidal_to_amsl(h, lat, lon) == pytest.approx(290.0)


def test_without_the_extra_heights_are_unchanged(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(geoid, "grid_path", lambda: None)
    geoid._geoid.cache_clear()
    try:
        assert geoid.undulation(0.8, 0.15) is None
        assert geoid.amsl_to_ellipsoidal(290.0, 0.8, 0.15) == 290.0
        assert geoid.ellipsoidal_to_amsl(290.0, 0.8, 0.15) == 290.0
        assert "pip install" in geoid.missing_reason()
    finally:
        geoid._geoid.cache_clear()
