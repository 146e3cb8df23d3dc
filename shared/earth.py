"""WGS84 Earth model: radii of curvature, normal gravity, Earth and transport rates, coordinates.

All angles in radians, distances in metres, rates in rad/s (see ``docs/conventions.md``).
Gravity is Somigliana's closed formula with the WGS84 free-air height correction
(NIMA TR8350.2, eq. 4-1 and 4-3; Groves 2013 eq. 2.134).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]

A = 6378137.0  #: semi-major axis [m]
F = 1.0 / 298.257223563  #: flattening [-]
B = A * (1.0 - F)  #: semi-minor axis [m]
E2 = F * (2.0 - F)  #: first eccentricity squared [-]
OMEGA_IE = 7.292115e-5  #: Earth rotation rate [rad/s]
GM = 3.986004418e14  #: gravitational constant [m^3/s^2]
G_EQUATOR = 9.7803253359  #: normal gravity at the equator [m/s^2]
G_POLE = 9.8321849378  #: normal gravity at the pole [m/s^2]
_K_SOMIGLIANA = (B * G_POLE) / (A * G_EQUATOR) - 1.0
_M_RATIO = OMEGA_IE**2 * A**2 * B / GM


def radii(lat: float) -> tuple[float, float]:
    """Meridian radius M and prime-vertical radius N [m] at latitude ``lat`` [rad]."""
    s2 = math.sin(lat) ** 2
    w = math.sqrt(1.0 - E2 * s2)
    return A * (1.0 - E2) / w**3, A / w


def normal_gravity(lat: float, h: float) -> float:
    """Magnitude of WGS84 normal gravity [m/s^2] (positive, pointing down) at ``lat``, ``h``."""
    s2 = math.sin(lat) ** 2
    g0 = G_EQUATOR * (1.0 + _K_SOMIGLIANA * s2) / math.sqrt(1.0 - E2 * s2)
    return g0 * (1.0 - 2.0 / A * (1.0 + F + _M_RATIO - 2.0 * F * s2) * h + 3.0 / A**2 * h**2)


def gravity_n(lat: float, h: float) -> Vec:
    """Normal gravity vector in NED [m/s^2], shape (3,)."""
    return np.array([0.0, 0.0, normal_gravity(lat, h)])


def omega_ie_n(lat: float) -> Vec:
    """Earth rate omega_ie^n resolved in NED [rad/s], shape (3,)."""
    return np.array([OMEGA_IE * math.cos(lat), 0.0, -OMEGA_IE * math.sin(lat)])


def omega_en_n(lat: float, h: float, v_n: Vec) -> Vec:
    """Transport rate omega_en^n [rad/s], shape (3,), for NED velocity ``v_n`` [m/s]."""
    m, n = radii(lat)
    return np.array([v_n[1] / (n + h), -v_n[0] / (m + h), -v_n[1] * math.tan(lat) / (n + h)])


def d_inv(lat: float, h: float) -> Vec:
    """Diagonal of D^-1 (VDMNav eq. (1)): [lat_dot, lon_dot, h_dot] = D^-1 v_n, shape (3,)."""
    m, n = radii(lat)
    return np.array([1.0 / (m + h), 1.0 / ((n + h) * math.cos(lat)), -1.0])


def lla_to_ecef(lla: Vec) -> Vec:
    """Curvilinear [lat, lon, h] to ECEF [m], shape (3,)."""
    lat, lon, h = float(lla[0]), float(lla[1]), float(lla[2])
    _, n = radii(lat)
    c = math.cos(lat)
    return np.array(
        [
            (n + h) * c * math.cos(lon),
            (n + h) * c * math.sin(lon),
            (n * (1.0 - E2) + h) * math.sin(lat),
        ]
    )


def ecef_to_lla(r_e: Vec) -> Vec:
    """ECEF [m] to [lat, lon, h] by fixed-point iteration (sub-millimetre at aircraft heights)."""
    x, y, z = float(r_e[0]), float(r_e[1]), float(r_e[2])
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - E2))
    h = 0.0
    for _ in range(6):
        _, n = radii(lat)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1.0 - E2 * n / (n + h)))
    return np.array([lat, lon, h])


def _r_ne(lat: float, lon: float) -> Vec:
    """Rotation ECEF -> NED at (lat, lon), shape (3, 3)."""
    sl, cl = math.sin(lat), math.cos(lat)
    so, co = math.sin(lon), math.cos(lon)
    return np.array([[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])


def lla_to_ned(lla: Vec, lla_ref: Vec) -> Vec:
    """NED offset [m] of ``lla`` from ``lla_ref`` (tangent plane at the reference), shape (3,)."""
    d = lla_to_ecef(lla) - lla_to_ecef(lla_ref)
    return _r_ne(float(lla_ref[0]), float(lla_ref[1])) @ d


def ned_to_lla(ned: Vec, lla_ref: Vec) -> Vec:
    """Inverse of :func:`lla_to_ned`."""
    r_e = lla_to_ecef(lla_ref) + _r_ne(float(lla_ref[0]), float(lla_ref[1])).T @ ned
    return ecef_to_lla(r_e)


def lla_to_ned_many(lla: Vec, lla_ref: Vec) -> Vec:
    """Vectorised :func:`lla_to_ned` for ``lla`` of shape (N, 3); returns (N, 3)."""
    lat, lon, h = lla[:, 0], lla[:, 1], lla[:, 2]
    n = A / np.sqrt(1.0 - E2 * np.sin(lat) ** 2)
    r_e = np.stack(
        [
            (n + h) * np.cos(lat) * np.cos(lon),
            (n + h) * np.cos(lat) * np.sin(lon),
            (n * (1.0 - E2) + h) * np.sin(lat),
        ],
        axis=1,
    )
    d = r_e - lla_to_ecef(lla_ref)
    return np.asarray(d @ _r_ne(float(lla_ref[0]), float(lla_ref[1])).T)


def ecef_to_lla_many(r_e: Vec) -> Vec:
    """Vectorised :func:`ecef_to_lla` for (N, 3) ECEF positions."""
    x, y, z = r_e[:, 0], r_e[:, 1], r_e[:, 2]
    lon = np.arctan2(y, x)
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1.0 - E2))
    h = np.zeros_like(p)
    for _ in range(6):
        n = A / np.sqrt(1.0 - E2 * np.sin(lat) ** 2)
        h = p / np.cos(lat) - n
        lat = np.arctan2(z, p * (1.0 - E2 * n / (n + h)))
    return np.stack([lat, lon, h], axis=1)


def ned_to_lla_many(ned: Vec, lla_ref: Vec) -> Vec:
    """Vectorised :func:`ned_to_lla` for (N, 3) NED offsets from one reference point."""
    r_e = lla_to_ecef(lla_ref)[None, :] + ned @ _r_ne(float(lla_ref[0]), float(lla_ref[1]))
    return ecef_to_lla_many(r_e)
