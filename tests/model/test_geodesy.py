import math

import numpy as np
import pytest

from agritwin.model.geodesy import (WGS84_A_M, WGS84_E2, GeoOrigin, ecef_to_geodetic, enu_to_geodetic,
                                  geodetic_to_ecef, geodetic_to_enu)

ORIGIN = GeoOrigin(47.3977, 8.5456, 410.0)


def test_round_trip_is_sub_millimetre_over_five_km():
    rng = np.random.default_rng(0)
    e, n, u = rng.uniform(-5000, 5000, 200), rng.uniform(-5000, 5000, 200), rng.uniform(-20, 20, 200)
    lat, lon, alt = enu_to_geodetic(e, n, u, origin=ORIGIN)
    e2, n2, u2 = geodetic_to_enu(lat, lon, alt, origin=ORIGIN)
    assert max(np.abs(e2 - e).max(), np.abs(n2 - n).max(), np.abs(u2 - u).max()) < 1e-6


def test_small_offsets_match_the_meridian_and_parallel_radii():
    # Independent check: near the origin one degree of latitude is the meridian radius M, one of longitude N·cos φ.
    phi = math.radians(ORIGIN.lat_deg)
    w = 1.0 - WGS84_E2 * math.sin(phi) ** 2
    m = WGS84_A_M * (1 - WGS84_E2) / w ** 1.5
    n_rad = WGS84_A_M / math.sqrt(w)
    d = 1e-5  # degrees: about a metre
    e, n, _ = geodetic_to_enu(ORIGIN.lat_deg + d, ORIGIN.lon_deg, ORIGIN.alt_m, origin=ORIGIN)
    assert abs(n - math.radians(d) * (m + ORIGIN.alt_m)) < 1e-6 and abs(e) < 1e-9
    e, n, _ = geodetic_to_enu(ORIGIN.lat_deg, ORIGIN.lon_deg + d, ORIGIN.alt_m, origin=ORIGIN)
    assert abs(e - math.radians(d) * (n_rad + ORIGIN.alt_m) * math.cos(phi)) < 1e-6


def test_ecef_of_known_points():
    x, y, z = geodetic_to_ecef(0.0, 0.0, 0.0)
    assert (x, y, z) == (WGS84_A_M, 0.0, 0.0)
    lat, lon, alt = ecef_to_geodetic(0.0, 0.0, 6356752.314245)  # the north pole on the ellipsoid
    assert abs(lat - 90.0) < 1e-9 and abs(alt) < 1e-6


def test_one_metre_east_and_north_at_the_equator():
    # WGS84: 1° of longitude on the equator is 111 319.49 m; 1° of latitude there is 110 574.28 m.
    o = GeoOrigin(0.0, 0.0, 0.0)
    lat, lon, _ = enu_to_geodetic(1.0, 0.0, 0.0, origin=o)
    assert float(lon) == pytest.approx(1.0 / 111319.49, rel=1e-6) and float(lat) == pytest.approx(0.0, abs=1e-12)
    lat, lon, _ = enu_to_geodetic(0.0, 1.0, 0.0, origin=o)
    assert float(lat) == pytest.approx(1.0 / 110574.28, rel=1e-5) and float(lon) == pytest.approx(0.0, abs=1e-12)


def test_the_tangent_plane_rises_above_the_ellipsoid_with_distance():
    # A point 1 km along the plane is about d²/(2R) ≈ 7.8 cm above the ellipsoid.
    _, _, alt = enu_to_geodetic(1000.0, 0.0, 0.0, origin=GeoOrigin(47.3977, 8.5456, 410.0))
    assert 0.07 < float(alt) - 410.0 < 0.09
