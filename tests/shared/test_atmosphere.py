"""The ISA troposphere density (shared.atmosphere) against the 1976 standard's table."""

from __future__ import annotations

import math

import pytest

from shared.atmosphere import H_MAX, RHO0, isa_density, isa_density_slope


@pytest.mark.parametrize(
    ("h", "rho"),
    [(0.0, 1.2250), (500.0, 1.1673), (1000.0, 1.1117), (2000.0, 1.0066), (3000.0, 0.9093)],
)
def test_density_matches_the_standard_table(h: float, rho: float) -> None:
    """The table is in geometric height, the model in geopotential: 0.03 % apart at 3 km."""
    assert isa_density(h) == pytest.approx(rho, abs=3e-4)


def test_slope_is_the_derivative_and_clamping_is_flat() -> None:
    for h in (-200.0, 450.0, 2500.0):
        num = (isa_density(h + 0.5) - isa_density(h - 0.5)) / 1.0
        assert isa_density_slope(h) == pytest.approx(num, rel=1e-6)
    assert isa_density(H_MAX + 5000.0) == isa_density(H_MAX)
    assert isa_density_slope(H_MAX + 1.0) == 0.0
    assert isa_density(math.nan) == RHO0
