"""Local tangent plane (east, north, up metres from a field origin) ↔ WGS84 latitude, longitude, height.

Exact on the ellipsoid, not a flat-earth approximation: ENU → ECEF by the rotation at the origin, ECEF → geodetic
by Heikkinen's closed form (no iteration, so every call takes the same arithmetic and the bytes are stable).
Pure numpy; scalars or arrays in, the same shape out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Ellipsoid:
    semi_major_m: float = 6378137.0  # WGS84 a
    inverse_flattening: float = 298.257223563  # WGS84 1/f

    @property
    def flattening(self) -> float:
        return 1.0 / self.inverse_flattening

    @property
    def semi_minor_m(self) -> float:
        return self.semi_major_m * (1.0 - self.flattening)

    @property
    def e2(self) -> float:
        """First eccentricity squared."""
        return self.flattening * (2.0 - self.flattening)


WGS84 = Ellipsoid()


def geodetic_to_ecef(lat_deg, lon_deg, alt_m, *, ellipsoid: Ellipsoid = WGS84) -> np.ndarray:
    """Earth-centred, earth-fixed x, y, z (metres) along the last axis."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    a, e2 = ellipsoid.semi_major_m, ellipsoid.e2
    n = a / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)  # prime-vertical radius of curvature
    x = (n + alt_m) * np.cos(lat) * np.cos(lon)
    y = (n + alt_m) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - e2) + alt_m) * np.sin(lat)
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef_to_geodetic(xyz, *, ellipsoid: Ellipsoid = WGS84) -> np.ndarray:
    """Latitude (deg), longitude (deg), height (m) along the last axis; Heikkinen (1982), exact to below 1 mm."""
    xyz = np.asarray(xyz, dtype=float)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    a, b, e2 = ellipsoid.semi_major_m, ellipsoid.semi_minor_m, ellipsoid.e2
    ep2 = (a * a - b * b) / (b * b)
    p = np.hypot(x, y)
    f = 54.0 * b * b * z * z
    g = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b)
    c = e2 * e2 * f * p * p / g**3
    s = np.cbrt(1.0 + c + np.sqrt(c * c + 2.0 * c))
    k = s + 1.0 + 1.0 / s
    pp = f / (3.0 * k * k * g * g)
    q = np.sqrt(1.0 + 2.0 * e2 * e2 * pp)
    r0 = -pp * e2 * p / (1.0 + q) + np.sqrt(
        0.5 * a * a * (1.0 + 1.0 / q) - pp * (1.0 - e2) * z * z / (q * (1.0 + q)) - 0.5 * pp * p * p
    )
    u = np.hypot(p - e2 * r0, z)
    v = np.sqrt((p - e2 * r0) ** 2 + (1.0 - e2) * z * z)
    z0 = b * b * z / (a * v)
    height = u * (1.0 - b * b / (a * v))
    lat = np.degrees(np.arctan2(z + ep2 * z0, p))
    lon = np.degrees(np.arctan2(y, x))
    return np.stack([lat, lon, height], axis=-1)


def _enu_rotation(lat_deg: float, lon_deg: float) -> np.ndarray:
    """Rows: the east, north, up unit vectors at the origin, in ECEF."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    return np.array([
        [-so, co, 0.0],
        [-sl * co, -sl * so, cl],
        [cl * co, cl * so, sl],
    ])


def enu_to_wgs84(east_m, north_m, up_m=0.0, *, origin_lat_deg: float, origin_lon_deg: float,
                 origin_alt_m: float = 0.0, ellipsoid: Ellipsoid = WGS84) -> np.ndarray:
    """Local east/north/up metres from the origin → latitude (deg), longitude (deg), height (m), last axis."""
    enu = np.stack(np.broadcast_arrays(np.asarray(east_m, float), np.asarray(north_m, float),
                                       np.asarray(up_m, float)), axis=-1)
    origin = geodetic_to_ecef(origin_lat_deg, origin_lon_deg, origin_alt_m, ellipsoid=ellipsoid)
    ecef = origin + enu @ _enu_rotation(origin_lat_deg, origin_lon_deg)
    return ecef_to_geodetic(ecef, ellipsoid=ellipsoid)


def wgs84_to_enu(lat_deg, lon_deg, alt_m=0.0, *, origin_lat_deg: float, origin_lon_deg: float,
                 origin_alt_m: float = 0.0, ellipsoid: Ellipsoid = WGS84) -> np.ndarray:
    """Latitude/longitude/height → local east, north, up metres from the origin, last axis."""
    ecef = geodetic_to_ecef(lat_deg, lon_deg, alt_m, ellipsoid=ellipsoid)
    origin = geodetic_to_ecef(origin_lat_deg, origin_lon_deg, origin_alt_m, ellipsoid=ellipsoid)
    return (ecef - origin) @ _enu_rotation(origin_lat_deg, origin_lon_deg).T
