"""The ISA 1976 troposphere: air density from height, the one atmosphere every part uses.

Height is the ellipsoidal height of ``docs/conventions.md`` taken as the ISA's geopotential
altitude: the geoid undulation (within +-100 m) moves the density by under 1 %.
"""

from __future__ import annotations

#: ISA sea-level density [kg/m^3]
RHO0 = 1.225
#: ``1 - L h / T0`` per metre (lapse 6.5 K/km over 288.15 K) and the density exponent
#: ``g / (R L) - 1``
LAPSE_PER_M = 2.25577e-5
EXPONENT = 4.2559
#: ISA sea-level pressure [Pa] and the pressure exponent ``g / (R L)`` (= EXPONENT + 1)
P0_PA = 101325.0
PRESSURE_EXPONENT = EXPONENT + 1.0
#: heights outside the troposphere model are clamped to this range [m]
H_MIN, H_MAX = -1000.0, 11000.0


def isa_density(h_m: float, rho0: float = RHO0) -> float:
    """ISA density [kg/m^3] at height ``h_m`` [m] (clamped to ``[H_MIN, H_MAX]``; a non-finite
    height gives the sea-level value), scaled to the sea-level density ``rho0``."""
    h = min(max(h_m, H_MIN), H_MAX) if h_m == h_m else 0.0
    return float(rho0 * (1.0 - LAPSE_PER_M * h) ** EXPONENT)


def isa_density_slope(h_m: float, rho0: float = RHO0) -> float:
    """``d rho / d h`` [kg/m^4] of :func:`isa_density` (0 where the height is clamped)."""
    if not (H_MIN < h_m < H_MAX):
        return 0.0
    return float(-rho0 * EXPONENT * LAPSE_PER_M * (1.0 - LAPSE_PER_M * h_m) ** (EXPONENT - 1.0))


def pressure_altitude(p_pa: float) -> float:
    """ISA pressure altitude [m] of a static pressure [Pa] (the standard 1013.25 hPa datum, as
    autopilots report it; its offset from the ellipsoidal height is the VDM's baro offset)."""
    return float((1.0 - (p_pa / P0_PA) ** (1.0 / PRESSURE_EXPONENT)) / LAPSE_PER_M)
