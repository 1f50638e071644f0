"""Local NED frame around the estimator origin: geodetic <-> local conversions.

PX4's map projection (lib/geo MapProjection): an azimuthal equidistant projection on a sphere,
centred on the origin. North/east are the great-circle distance and bearing from the origin;
down is ``origin.alt_m - alt_m``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contract.physical_constants import EARTH_RADIUS_M



@dataclass(frozen=True, slots=True)
class LocalOrigin:
    """Where local NED (0, 0, 0) is: latitude, longitude (deg, WGS84), altitude AMSL (m)."""

    lat_deg: float
    lon_deg: float
    alt_m: float

    def __post_init__(self) -> None:
        for name in ("lat_deg", "lon_deg", "alt_m"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
                raise ValueError(f"LocalOrigin.{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"LocalOrigin.lat_deg must be within [-90, 90], got {self.lat_deg}")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"LocalOrigin.lon_deg must be within [-180, 180], got {self.lon_deg}")

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float) -> np.ndarray:
        """Geodetic point -> NED offset from this origin (m), shape (3,)."""
        return geodetic_to_local(self, lat_deg, lon_deg, alt_m)

    def to_geodetic(self, pos_ned_m) -> tuple[float, float, float]:
        """NED offset from this origin (m) -> (lat_deg, lon_deg, alt_m AMSL)."""
        return local_to_geodetic(self, pos_ned_m)


def geodetic_to_local(origin: LocalOrigin, lat_deg: float, lon_deg: float, alt_m: float) -> np.ndarray:
    """(lat, lon in deg, alt AMSL in m) -> NED offset from ``origin`` in m."""
    for name, value in (("lat_deg", lat_deg), ("lon_deg", lon_deg), ("alt_m", alt_m)):
        if not math.isfinite(value):
            raise ValueError(f"geodetic_to_local: {name} must be finite, got {value!r}")
    lat0 = math.radians(origin.lat_deg)
    lat = math.radians(lat_deg)
    d_lon = math.radians(lon_deg - origin.lon_deg)
    sin_lat0, cos_lat0 = math.sin(lat0), math.cos(lat0)
    sin_lat, cos_lat = math.sin(lat), math.cos(lat)
    # arc from the origin by the haversine formula (same value as PX4's acos of the dot product,
    # but exact for points millimetres away)
    half = math.sin((lat - lat0) * 0.5) ** 2 + cos_lat * cos_lat0 * math.sin(d_lon * 0.5) ** 2
    arc_rad = 2.0 * math.asin(min(1.0, math.sqrt(half)))
    if arc_rad > math.pi * (1.0 - 1e-9):
        raise ValueError(f"geodetic_to_local: ({lat_deg}, {lon_deg}) is at the antipode of the origin")
    scale = arc_rad / math.sin(arc_rad) if arc_rad > 0.0 else 1.0
    north_m = scale * (cos_lat0 * sin_lat - sin_lat0 * cos_lat * math.cos(d_lon)) * EARTH_RADIUS_M
    east_m = scale * cos_lat * math.sin(d_lon) * EARTH_RADIUS_M
    return np.array([north_m, east_m, origin.alt_m - alt_m])


def local_to_geodetic(origin: LocalOrigin, pos_ned_m) -> tuple[float, float, float]:
    """NED offset from ``origin`` in m -> (lat_deg, lon_deg, alt_m AMSL)."""
    try:
        north_m, east_m, down_m = (float(v) for v in pos_ned_m)
    except (TypeError, ValueError):
        raise ValueError(f"local_to_geodetic: pos_ned_m must be 3 numbers, got {pos_ned_m!r}") from None
    if not (math.isfinite(north_m) and math.isfinite(east_m) and math.isfinite(down_m)):
        raise ValueError(f"local_to_geodetic: pos_ned_m must be finite, got {pos_ned_m!r}")
    x_rad = north_m / EARTH_RADIUS_M
    y_rad = east_m / EARTH_RADIUS_M
    arc_rad = math.hypot(x_rad, y_rad)
    alt_m = origin.alt_m - down_m
    if arc_rad == 0.0:
        return origin.lat_deg, origin.lon_deg, alt_m
    if arc_rad > math.pi * (1.0 - 1e-9):
        raise ValueError(f"local_to_geodetic: {pos_ned_m!r} lies beyond the antipode of the origin")
    lat0 = math.radians(origin.lat_deg)
    sin_c, cos_c = math.sin(arc_rad), math.cos(arc_rad)
    sin_lat0, cos_lat0 = math.sin(lat0), math.cos(lat0)
    lat_rad = math.asin(max(-1.0, min(1.0, cos_c * sin_lat0 + x_rad * sin_c * cos_lat0 / arc_rad)))
    d_lon_rad = math.atan2(y_rad * sin_c, arc_rad * cos_lat0 * cos_c - x_rad * sin_lat0 * sin_c)
    lon_deg = origin.lon_deg + math.degrees(d_lon_rad)
    if not -180.0 <= lon_deg < 180.0:
        lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
    return math.degrees(lat_rad), lon_deg, alt_m
