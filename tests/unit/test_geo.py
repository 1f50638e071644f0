"""sitl.geo: PX4's azimuthal equidistant projection around home, and home parsing."""

import math

import numpy as np
import pytest

from contract.physical_constants import EARTH_RADIUS_M
from sitl.geo import (
    DEFAULT_HOME,
    GeoPoint,
    geodetic_to_ned,
    ned_to_geodetic,
    parse_home,
)


def great_circle_m(lat1_deg, lon1_deg, lat2_deg, lon2_deg):
    """Independent haversine distance on the same sphere."""
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dp, dl = p2 - p1, math.radians(lon2_deg - lon1_deg)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS_M * math.asin(math.sqrt(h))


def initial_bearing_rad(lat1_deg, lon1_deg, lat2_deg, lon2_deg):
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dl = math.radians(lon2_deg - lon1_deg)
    return math.atan2(math.sin(dl) * math.cos(p2), math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl))


def test_default_home_is_px4_irchel_park():
    assert (DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m) == (47.397742, 8.545594, 488.0)
    assert EARTH_RADIUS_M == 6371000.0


def test_origin_maps_to_home():
    lat, lon, alt = ned_to_geodetic(DEFAULT_HOME, (0.0, 0.0, 0.0))
    assert (lat, lon, alt) == (DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m)
    ned = geodetic_to_ned(DEFAULT_HOME, DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m)
    assert np.all(ned == 0.0), ned


def test_one_metre_north_is_one_earth_radius_fraction_of_latitude():
    lat, lon, alt = ned_to_geodetic(DEFAULT_HOME, (1.0, 0.0, -2.0))
    expected_dlat_deg = math.degrees(1.0 / EARTH_RADIUS_M)  # 8.9932e-6 deg
    assert abs((lat - DEFAULT_HOME.lat_deg) - expected_dlat_deg) < 1e-12, (lat, expected_dlat_deg)
    assert abs(lon - DEFAULT_HOME.lon_deg) < 1e-15, lon
    assert alt == pytest.approx(490.0, abs=1e-12), alt


def test_one_metre_east_scales_with_cos_latitude():
    lat, lon, _ = ned_to_geodetic(DEFAULT_HOME, (0.0, 1.0, 0.0))
    expected_dlon_deg = math.degrees(1.0 / (EARTH_RADIUS_M * math.cos(math.radians(DEFAULT_HOME.lat_deg))))
    assert abs((lon - DEFAULT_HOME.lon_deg) - expected_dlon_deg) < 1e-11, (lon, expected_dlon_deg)
    # moving east along a great circle drifts toward the equator by a second-order amount
    assert abs(lat - DEFAULT_HOME.lat_deg) < 1e-11, lat


@pytest.mark.parametrize(
    "home",
    [DEFAULT_HOME, GeoPoint(0.0, 0.0, 0.0), GeoPoint(-33.9, 151.2, 40.0), GeoPoint(71.0, 179.999, 5.0), GeoPoint(-80.0, -179.5, 2800.0)],
)
def test_round_trip_and_equidistance(home):
    rng = np.random.default_rng(7)
    worst_round_trip_m = 0.0
    for _ in range(300):
        scale_m = 10.0 ** rng.uniform(-3, 5)  # 1 mm .. 100 km
        ned = rng.normal(size=3) * scale_m
        lat, lon, alt = ned_to_geodetic(home, ned)
        back = geodetic_to_ned(home, lat, lon, alt)
        worst_round_trip_m = max(worst_round_trip_m, float(np.max(np.abs(back - ned))))
        # azimuthal equidistant: planar distance and bearing are great-circle distance and bearing
        dist = great_circle_m(home.lat_deg, home.lon_deg, lat, lon)
        horizontal = math.hypot(ned[0], ned[1])
        assert abs(dist - horizontal) < 1e-6 + 1e-9 * horizontal, (ned, dist, horizontal)
        if horizontal > 1.0:
            bearing = initial_bearing_rad(home.lat_deg, home.lon_deg, lat, lon)
            err = (bearing - math.atan2(ned[1], ned[0]) + math.pi) % (2 * math.pi) - math.pi
            assert abs(err) < 1e-8, (ned, bearing)
        assert -180.0 <= lon < 180.0, lon
    assert worst_round_trip_m < 1e-6, f"worst round-trip error {worst_round_trip_m:.3e} m"


def test_geodetic_round_trip_from_lat_lon():
    lat, lon, alt = 47.40, 8.55, 500.0
    ned = geodetic_to_ned(DEFAULT_HOME, lat, lon, alt)
    lat2, lon2, alt2 = ned_to_geodetic(DEFAULT_HOME, ned)
    assert abs(lat2 - lat) < 1e-12 and abs(lon2 - lon) < 1e-12 and abs(alt2 - alt) < 1e-9, (lat2, lon2, alt2)
    # roughly 253 m north, 337 m east, 12 m up of Irchel Park
    assert 240 < ned[0] < 265 and 325 < ned[1] < 350 and ned[2] == pytest.approx(-12.0), ned


def test_parse_home_accepts_spaces_and_signs():
    home = parse_home(" -33.8568, 151.2153 , 58")
    assert home == GeoPoint(-33.8568, 151.2153, 58.0), home


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("47.3,8.5", "3 comma-separated"),
        ("47.3,8.5,488,1", "3 comma-separated"),
        ("47.3,east,488", "longitude is not a number"),
        ("", "3 comma-separated"),
        ("91,8.5,488", "lat_deg must be within"),
        ("47,181,488", "lon_deg must be within"),
        ("nan,8.5,488", "finite"),
        ("47,8.5,inf", "finite"),
    ],
)
def test_parse_home_rejects_bad_text(text, fragment):
    with pytest.raises(ValueError) as info:
        parse_home(text)
    assert fragment in str(info.value), str(info.value)


def test_parse_home_rejects_non_string():
    with pytest.raises(ValueError, match="must be a string"):
        parse_home(47.3)


def test_bad_positions_raise_value_error():
    with pytest.raises(ValueError, match="3 numbers"):
        ned_to_geodetic(DEFAULT_HOME, (1.0, 2.0))
    with pytest.raises(ValueError, match="finite"):
        ned_to_geodetic(DEFAULT_HOME, (1.0, float("nan"), 0.0))
    with pytest.raises(ValueError, match="antipode"):
        ned_to_geodetic(DEFAULT_HOME, (math.pi * EARTH_RADIUS_M, 0.0, 0.0))
    with pytest.raises(ValueError, match="antipode"):
        geodetic_to_ned(DEFAULT_HOME, -DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg - 180.0, 0.0)
    with pytest.raises(ValueError, match="lat_deg"):
        geodetic_to_ned(DEFAULT_HOME, 95.0, 8.0, 0.0)


def test_geopoint_is_frozen_and_validated():
    with pytest.raises(Exception):
        DEFAULT_HOME.lat_deg = 0.0  # frozen
    with pytest.raises(ValueError, match="must be a number"):
        GeoPoint("47", 8.0, 0.0)
