"""Geodesy around the home point: NED metres <-> latitude, longitude, altitude.

The horizontal mapping is PX4's map projection (``lib/geo`` ``MapProjection``): an azimuthal
equidistant projection on a sphere of radius ``CONSTANTS_RADIUS_OF_EARTH``, centred on home.
North and east offsets are therefore great-circle distance and bearing from home, the same
numbers a PX4 estimator computes when it projects a GPS fix onto its local frame, so the
simulator and the flight stack agree on where "0 m north, 0 m east" is to the millimetre.
Altitude is above mean sea level: ``alt_m = home.alt_m - down_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contract.physical_constants import EARTH_RADIUS_M


# The farthest a point may lie from home on the sphere: the projection is singular at the
# antipode, where every bearing reaches the same point.
_MAX_ARC_RAD = math.pi * (1.0 - 1e-9)


@dataclass(frozen=True, slots=True)
class GeoPoint:
    """A geodetic position: latitude and longitude in degrees (WGS84), altitude AMSL in m."""

    lat_deg: float
    lon_deg: float
    alt_m: float  # above mean sea level

    def __post_init__(self) -> None:
        for name in ("lat_deg", "lon_deg", "alt_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"GeoPoint.{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"GeoPoint.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"GeoPoint.lat_deg must be within [-90, 90] deg, got {self.lat_deg}")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"GeoPoint.lon_deg must be within [-180, 180] deg, got {self.lon_deg}")


# PX4's default SITL home: Irchel Park, Zurich (PX4-SITL_gazebo-classic gazebo_gps_plugin
# kDefaultHomeLatitude / kDefaultHomeLongitude, gazebo_barometer_plugin DEFAULT_HOME_ALT_AMSL;
# the same point PX4_HOME_LAT / PX4_HOME_LON / PX4_HOME_ALT default to).
DEFAULT_HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_m=488.0)


def parse_home(text: str) -> GeoPoint:
    """Parse ``"lat,lon,alt"`` (degrees, degrees, metres AMSL) into a GeoPoint.

    Raises ValueError naming the problem: wrong field count, a field that is not a number,
    or a value out of range.
    """
    if not isinstance(text, str):
        raise ValueError(f"home must be a string 'lat,lon,alt', got {type(text).__name__}")
    fields = [field.strip() for field in text.split(",")]
    if len(fields) != 3:
        raise ValueError(
            f"home must be 'lat,lon,alt' (3 comma-separated numbers), got {len(fields)} field(s): {text!r}"
        )
    values = []
    for name, field in zip(("latitude", "longitude", "altitude"), fields):
        try:
            values.append(float(field))
        except ValueError:
            raise ValueError(f"home {name} is not a number: {field!r} in {text!r}") from None
    try:
        return GeoPoint(*values)
    except ValueError as error:
        raise ValueError(f"home {text!r}: {error}") from None


def _three_finite(pos_ned_m) -> tuple[float, float, float]:
    try:
        north_m, east_m, down_m = (float(v) for v in pos_ned_m)
    except (TypeError, ValueError):
        raise ValueError(f"pos_ned_m must be 3 numbers (north, east, down in m), got {pos_ned_m!r}") from None
    if not (math.isfinite(north_m) and math.isfinite(east_m) and math.isfinite(down_m)):
        raise ValueError(f"pos_ned_m must be finite, got {pos_ned_m!r}")
    return north_m, east_m, down_m


def _wrap_lon_deg(lon_deg: float) -> float:
    """Wrap a longitude into [-180, 180)."""
    return (lon_deg + 180.0) % 360.0 - 180.0


def ned_to_geodetic(home: GeoPoint, pos_ned_m) -> tuple[float, float, float]:
    """NED offset from home (m) -> (lat_deg, lon_deg, alt_m AMSL).

    Inverse azimuthal equidistant projection (PX4 ``MapProjection::reproject``): the point lies
    at great-circle distance ``hypot(north, east)`` from home along bearing ``atan2(east, north)``.
    """
    north_m, east_m, down_m = _three_finite(pos_ned_m)
    x_rad = north_m / EARTH_RADIUS_M
    y_rad = east_m / EARTH_RADIUS_M
    c = math.hypot(x_rad, y_rad)  # arc from home, rad
    if c > _MAX_ARC_RAD:
        raise ValueError(
            f"pos_ned_m {pos_ned_m!r} is {c * EARTH_RADIUS_M:.0f} m from home, beyond the antipode"
        )
    lat0 = math.radians(home.lat_deg)
    alt_m = home.alt_m - down_m
    if c == 0.0:
        return home.lat_deg, home.lon_deg, alt_m
    sin_c = math.sin(c)
    cos_c = math.cos(c)
    sin_lat0 = math.sin(lat0)
    cos_lat0 = math.cos(lat0)
    arg = cos_c * sin_lat0 + x_rad * sin_c * cos_lat0 / c
    lat_rad = math.asin(min(1.0, max(-1.0, arg)))
    d_lon_rad = math.atan2(y_rad * sin_c, c * cos_lat0 * cos_c - x_rad * sin_lat0 * sin_c)
    # add the offset in degrees to home's own longitude so a zero offset returns it bit-exactly
    lon_deg = home.lon_deg + math.degrees(d_lon_rad)
    if not -180.0 <= lon_deg < 180.0:
        lon_deg = _wrap_lon_deg(lon_deg)
    return math.degrees(lat_rad), lon_deg, alt_m


def geodetic_to_ned(home: GeoPoint, lat_deg: float, lon_deg: float, alt_m: float) -> np.ndarray:
    """(lat_deg, lon_deg, alt_m AMSL) -> NED offset from home (m), shape (3,).

    Azimuthal equidistant projection (PX4 ``MapProjection::project``). The arc from home is
    computed with the haversine form, which equals PX4's ``acos`` of the dot product but keeps
    full precision for points a few millimetres from home.
    """
    point = GeoPoint(lat_deg, lon_deg, alt_m)  # validates the inputs
    lat0 = math.radians(home.lat_deg)
    lon0 = math.radians(home.lon_deg)
    lat = math.radians(point.lat_deg)
    d_lon = math.radians(point.lon_deg) - lon0
    sin_lat, cos_lat = math.sin(lat), math.cos(lat)
    sin_lat0, cos_lat0 = math.sin(lat0), math.cos(lat0)
    haversine = math.sin((lat - lat0) / 2.0) ** 2 + cos_lat * cos_lat0 * math.sin(d_lon / 2.0) ** 2
    c = 2.0 * math.asin(min(1.0, math.sqrt(haversine)))  # arc from home, rad
    if c > _MAX_ARC_RAD:
        raise ValueError(f"({lat_deg}, {lon_deg}) is at the antipode of home, where the projection is undefined")
    k = c / math.sin(c) if c > 0.0 else 1.0
    north_m = k * (cos_lat0 * sin_lat - sin_lat0 * cos_lat * math.cos(d_lon)) * EARTH_RADIUS_M
    east_m = k * cos_lat * math.sin(d_lon) * EARTH_RADIUS_M
    return np.array([north_m, east_m, home.alt_m - point.alt_m])
