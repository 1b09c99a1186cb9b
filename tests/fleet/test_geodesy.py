"""Local tangent plane ↔ WGS84: round trips and known lengths of a degree."""

import numpy as np
import pytest

from agritwin.fleet.geodesy import ecef_to_geodetic, enu_to_wgs84, geodetic_to_ecef, wgs84_to_enu

ORIGIN = dict(origin_lat_deg=47.3977, origin_lon_deg=8.5456, origin_alt_m=410.0)


def test_origin_maps_to_itself():
    lat, lon, alt = enu_to_wgs84(0.0, 0.0, **ORIGIN)
    assert (lat, lon, alt) == pytest.approx((47.3977, 8.5456, 410.0), abs=1e-9)


def test_round_trip_is_exact_to_a_micrometre():
    rng = np.random.default_rng(0)
    en = rng.uniform(-2000, 2000, size=(50, 2))
    geo = enu_to_wgs84(en[:, 0], en[:, 1], **ORIGIN)
    back = wgs84_to_enu(geo[:, 0], geo[:, 1], geo[:, 2], **ORIGIN)
    assert np.allclose(back[:, :2], en, atol=1e-6) and np.allclose(back[:, 2], 0.0, atol=1e-6)


@pytest.mark.parametrize("lat, lon, alt", [(0.0, 0.0, 0.0), (-33.9, 151.2, 12.0), (89.9, -120.0, 3000.0), (47.4, 8.55, 400.0)])
def test_ecef_round_trip(lat, lon, alt):
    assert ecef_to_geodetic(geodetic_to_ecef(lat, lon, alt)) == pytest.approx([lat, lon, alt], abs=1e-7)


def test_one_metre_east_and_north_at_the_equator():
    # WGS84: 1° of longitude on the equator is 111 319.49 m; 1° of latitude there is 110 574.28 m.
    lat, lon, _ = enu_to_wgs84(1.0, 0.0, origin_lat_deg=0.0, origin_lon_deg=0.0)
    assert lon == pytest.approx(1.0 / 111319.49, rel=1e-6) and lat == pytest.approx(0.0, abs=1e-12)
    lat, lon, _ = enu_to_wgs84(0.0, 1.0, origin_lat_deg=0.0, origin_lon_deg=0.0)
    assert lat == pytest.approx(1.0 / 110574.28, rel=1e-5) and lon == pytest.approx(0.0, abs=1e-12)


def test_the_tangent_plane_rises_above_the_ellipsoid_with_distance():
    # A point 1 km along the plane is about d²/(2R) ≈ 7.8 cm above the ellipsoid.
    _, _, alt = enu_to_wgs84(1000.0, 0.0, **ORIGIN)
    assert 0.07 < alt - 410.0 < 0.09
