"""PX4's map projection (lib/geo MapProjection), the one both processes use, so that the
simulator's ground truth and the estimator's local frame agree on where "0 m north, 0 m east" is
to the millimetre: an azimuthal equidistant projection on a sphere of radius EARTH_RADIUS_M
centred on an origin. North and east are the great-circle distance and bearing from the origin.
Pure math on floats; each side wraps it with its own types and input checks (sitl/geo.py,
autopilot/estimator/local_frame.py).
"""
from __future__ import annotations

import math

from contract.physical_constants import EARTH_RADIUS_M

# The farthest a point may lie from the origin on the sphere: the projection is singular at the
# antipode, where every bearing reaches the same point.
MAX_ARC_RAD = math.pi * (1.0 - 1e-9)


def project(lat0_deg: float, lon0_deg: float, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """(lat, lon) in deg -> (north_m, east_m) from the origin (lat0, lon0) (PX4
    MapProjection::project). The arc is computed with the haversine form, which equals PX4's acos
    of the dot product but keeps full precision for points millimetres from the origin.
    ValueError at the antipode."""
    lat0 = math.radians(lat0_deg)
    lat = math.radians(lat_deg)
    d_lon = math.radians(lon_deg - lon0_deg)
    sin_lat0, cos_lat0 = math.sin(lat0), math.cos(lat0)
    sin_lat, cos_lat = math.sin(lat), math.cos(lat)
    half = math.sin((lat - lat0) * 0.5) ** 2 + cos_lat * cos_lat0 * math.sin(d_lon * 0.5) ** 2
    arc_rad = 2.0 * math.asin(min(1.0, math.sqrt(half)))
    if arc_rad > MAX_ARC_RAD:
        raise ValueError(f"({lat_deg}, {lon_deg}) is at the antipode of ({lat0_deg}, {lon0_deg}), "
                         "where the projection is undefined")
    scale = arc_rad / math.sin(arc_rad) if arc_rad > 0.0 else 1.0
    north_m = scale * (cos_lat0 * sin_lat - sin_lat0 * cos_lat * math.cos(d_lon)) * EARTH_RADIUS_M
    east_m = scale * cos_lat * math.sin(d_lon) * EARTH_RADIUS_M
    return north_m, east_m


def reproject(lat0_deg: float, lon0_deg: float, north_m: float, east_m: float) -> tuple[float, float]:
    """(north_m, east_m) from the origin (lat0, lon0) -> (lat, lon) in deg, longitude in
    [-180, 180) (PX4 MapProjection::reproject): the point at great-circle distance
    hypot(north, east) along bearing atan2(east, north). A zero offset returns the origin
    bit-exactly. ValueError beyond the antipode."""
    x_rad = north_m / EARTH_RADIUS_M
    y_rad = east_m / EARTH_RADIUS_M
    arc_rad = math.hypot(x_rad, y_rad)
    if arc_rad == 0.0:
        return lat0_deg, lon0_deg
    if arc_rad > MAX_ARC_RAD:
        raise ValueError(f"({north_m}, {east_m}) m is {arc_rad * EARTH_RADIUS_M:.0f} m from "
                         f"({lat0_deg}, {lon0_deg}), beyond the antipode")
    lat0 = math.radians(lat0_deg)
    sin_c, cos_c = math.sin(arc_rad), math.cos(arc_rad)
    sin_lat0, cos_lat0 = math.sin(lat0), math.cos(lat0)
    lat_rad = math.asin(max(-1.0, min(1.0, cos_c * sin_lat0 + x_rad * sin_c * cos_lat0 / arc_rad)))
    d_lon_rad = math.atan2(y_rad * sin_c, arc_rad * cos_lat0 * cos_c - x_rad * sin_lat0 * sin_c)
    # the offset in degrees added to the origin's own longitude
    lon_deg = lon0_deg + math.degrees(d_lon_rad)
    if not -180.0 <= lon_deg < 180.0:
        lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
    return math.degrees(lat_rad), lon_deg
