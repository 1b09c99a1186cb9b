"""WGS84 latitude/longitude/height ↔ local east-north-up metres about an origin (local tangent plane).

Exact transforms through Earth-centred Earth-fixed (ECEF) coordinates, not a flat-earth approximation: the round
trip is sub-millimetre over tens of kilometres. Works on scalars or numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WGS84_A_M = 6378137.0                     # semi-major axis
WGS84_F = 1.0 / 298.257223563             # flattening
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)      # first eccentricity squared
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)   # semi-minor axis
WGS84_EP2 = WGS84_E2 / (1.0 - WGS84_E2)   # second eccentricity squared
# Bowring's latitude converges to < 1e-12 rad in two or three passes for points near the surface.
ECEF_TO_GEODETIC_ITERATIONS = 4


@dataclass(frozen=True)
class GeoOrigin:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


def geodetic_to_ecef(lat_deg, lon_deg, alt_m):
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    x = (n + alt_m) * np.cos(lat) * np.cos(lon)
    y = (n + alt_m) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + alt_m) * np.sin(lat)
    return x, y, z


def ecef_to_geodetic(x, y, z):
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    for _ in range(ECEF_TO_GEODETIC_ITERATIONS):
        beta = np.arctan2((1.0 - WGS84_F) * np.sin(lat), np.cos(lat))
        lat = np.arctan2(z + WGS84_EP2 * WGS84_B_M * np.sin(beta) ** 3,
                         p - WGS84_E2 * WGS84_A_M * np.cos(beta) ** 3)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    alt = p * np.cos(lat) + (z + WGS84_E2 * n * np.sin(lat)) * np.sin(lat) - n
    return np.degrees(lat), np.degrees(lon), alt


def _rotation(origin: GeoOrigin) -> np.ndarray:
    lat, lon = np.radians(origin.lat_deg), np.radians(origin.lon_deg)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


def geodetic_to_enu(lat_deg, lon_deg, alt_m, *, origin: GeoOrigin):
    """(east_m, north_m, up_m) of points relative to origin."""
    x, y, z = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
    x0, y0, z0 = geodetic_to_ecef(origin.lat_deg, origin.lon_deg, origin.alt_m)
    d = np.stack(np.broadcast_arrays(np.asarray(x - x0), np.asarray(y - y0), np.asarray(z - z0)))
    e, n, u = np.tensordot(_rotation(origin), d, axes=1)
    return e, n, u


def enu_to_geodetic(east_m, north_m, up_m, *, origin: GeoOrigin):
    """(lat_deg, lon_deg, alt_m) of local points about origin."""
    enu = np.stack(np.broadcast_arrays(np.asarray(east_m, float), np.asarray(north_m, float), np.asarray(up_m, float)))
    dx, dy, dz = np.tensordot(_rotation(origin).T, enu, axes=1)
    x0, y0, z0 = geodetic_to_ecef(origin.lat_deg, origin.lon_deg, origin.alt_m)
    return ecef_to_geodetic(x0 + dx, y0 + dy, z0 + dz)
