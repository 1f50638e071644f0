"""Local NED frame around the estimator origin: geodetic <-> local conversions.

PX4's map projection (lib/geo MapProjection): an azimuthal equidistant projection on a sphere,
centred on the origin. North/east are the great-circle distance and bearing from the origin;
down is ``origin.alt_m - alt_m``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contract.map_projection import project, reproject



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
    """(lat, lon in deg, alt AMSL in m) -> NED offset from ``origin`` in m (PX4's map projection,
    contract/map_projection.py)."""
    for name, value in (("lat_deg", lat_deg), ("lon_deg", lon_deg), ("alt_m", alt_m)):
        if not math.isfinite(value):
            raise ValueError(f"geodetic_to_local: {name} must be finite, got {value!r}")
    try:
        north_m, east_m = project(origin.lat_deg, origin.lon_deg, lat_deg, lon_deg)
    except ValueError as error:
        raise ValueError(f"geodetic_to_local: {error}") from None
    return np.array([north_m, east_m, origin.alt_m - alt_m])


def local_to_geodetic(origin: LocalOrigin, pos_ned_m) -> tuple[float, float, float]:
    """NED offset from ``origin`` in m -> (lat_deg, lon_deg, alt_m AMSL)."""
    try:
        north_m, east_m, down_m = (float(v) for v in pos_ned_m)
    except (TypeError, ValueError):
        raise ValueError(f"local_to_geodetic: pos_ned_m must be 3 numbers, got {pos_ned_m!r}") from None
    if not (math.isfinite(north_m) and math.isfinite(east_m) and math.isfinite(down_m)):
        raise ValueError(f"local_to_geodetic: pos_ned_m must be finite, got {pos_ned_m!r}")
    try:
        lat_deg, lon_deg = reproject(origin.lat_deg, origin.lon_deg, north_m, east_m)
    except ValueError as error:
        raise ValueError(f"local_to_geodetic: {error}") from None
    return lat_deg, lon_deg, origin.alt_m - down_m
