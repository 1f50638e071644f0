"""The location fields of COMMAND_LONG / COMMAND_INT (param5-7, or x, y, z and the frame),
decoded as PX4's mavlink_receiver.cpp and navigator read them. Each returns the value or a str
saying why it is not valid (the dispatcher refuses with it)."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.items import DEG_E7_PER_DEG

INT32_MAX = 2**31 - 1        # COMMAND_INT x and y both INT32_MAX: no location (MAVLink, PX4 mavlink_receiver.cpp)
NAN_BITS_AS_INT = 0x7FF80000  # a float NaN's bits sent as x and y: PX4 refuses it ("x/y invalid")

FRAMES_AMSL = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)
FRAMES_ABOVE_HOME = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)


def global_lat_lon(req, what: str) -> tuple[float, float] | str:
    """(lat_deg, lon_deg) of param5/6; NaN, NaN when not given (COMMAND_LONG: NaN, COMMAND_INT:
    x = y = INT32_MAX). One of them missing, or out of range: a str."""
    if req.is_int:
        x, y = req.params[4], req.params[5]
        if x == NAN_BITS_AS_INT and y == NAN_BITS_AS_INT:
            return f"{what}: x/y hold a float NaN sent as integers (use INT32_MAX for no location)"
        if x == INT32_MAX and y == INT32_MAX:
            return math.nan, math.nan
        lat, lon = x / DEG_E7_PER_DEG, y / DEG_E7_PER_DEG
    else:
        lat, lon = float(req.params[4]), float(req.params[5])
        if math.isnan(lat) and math.isnan(lon):
            return math.nan, math.nan
    if not (math.isfinite(lat) and math.isfinite(lon)) or abs(lat) > 90.0 or abs(lon) > 180.0:
        return f"{what}: location {lat}, {lon} is not valid"
    return lat, lon


def altitude_amsl_m(req, home, what: str) -> float | str:
    """param7 / z as an altitude AMSL (m): COMMAND_LONG and the global frames as given, the
    relative-altitude frames above home; NaN stays NaN (not given). home: Home or None."""
    alt = float(req.params[6])
    if math.isinf(alt):
        return f"{what}: altitude {alt} is not finite"
    if not req.is_int or req.frame in FRAMES_AMSL:
        return alt
    if req.frame in FRAMES_ABOVE_HOME:
        if math.isnan(alt):
            return alt
        if home is None:
            return f"{what}: altitude above home given, but there is no home position yet"
        return home.alt_m + alt
    return f"{what}: COMMAND_INT frame {req.frame} not supported (use a global frame)"


def global_location(req, home, what: str) -> tuple[float, float, float] | str:
    """(lat_deg, lon_deg, alt_m AMSL) of a command's location, NaN where not given (the two
    functions above); a str saying why it is not valid."""
    lat_lon = global_lat_lon(req, what)
    if isinstance(lat_lon, str):
        return lat_lon
    alt = altitude_amsl_m(req, home, what)
    if isinstance(alt, str):
        return alt
    return lat_lon[0], lat_lon[1], alt
