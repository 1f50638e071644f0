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

from contract.map_projection import project, reproject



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


def ned_to_geodetic(home: GeoPoint, pos_ned_m) -> tuple[float, float, float]:
    """NED offset from home (m) -> (lat_deg, lon_deg, alt_m AMSL), by PX4's inverse map
    projection (contract/map_projection.py ``reproject``)."""
    north_m, east_m, down_m = _three_finite(pos_ned_m)
    try:
        lat_deg, lon_deg = reproject(home.lat_deg, home.lon_deg, north_m, east_m)
    except ValueError as error:
        raise ValueError(f"pos_ned_m {pos_ned_m!r} from home: {error}") from None
    return lat_deg, lon_deg, home.alt_m - down_m


def geodetic_to_ned(home: GeoPoint, lat_deg: float, lon_deg: float, alt_m: float) -> np.ndarray:
    """(lat_deg, lon_deg, alt_m AMSL) -> NED offset from home (m), shape (3,), by PX4's map
    projection (contract/map_projection.py ``project``)."""
    point = GeoPoint(lat_deg, lon_deg, alt_m)  # validates the inputs
    try:
        north_m, east_m = project(home.lat_deg, home.lon_deg, point.lat_deg, point.lon_deg)
    except ValueError as error:
        raise ValueError(f"home {home.lat_deg, home.lon_deg}: {error}") from None
    return np.array([north_m, east_m, home.alt_m - point.alt_m])
