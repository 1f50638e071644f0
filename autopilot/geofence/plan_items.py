"""The MAVLink plan items the fence and the rally points are made of: commands, frames, locations.

An item is duck-typed like the plan store's MissionItem: `command, frame, param1..param4,
x (latitude degE7), y (longitude degE7), z (altitude m, in the item's frame), seq`. Reading a
location checks it and raises PlanItemError naming the item, never anything else.
"""
from __future__ import annotations

import math

from autopilot.mission.items import DEG_E7_PER_DEG

# MAV_MISSION_TYPE (MAVLink common.xml)
MISSION_TYPE_FENCE = 1
MISSION_TYPE_RALLY = 2

# MAV_CMD (MAVLink common.xml)
NAV_FENCE_RETURN_POINT = 5000
NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001   # param1: vertex count of its polygon
NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002   # param1: vertex count of its polygon
NAV_FENCE_CIRCLE_INCLUSION = 5003           # param1: radius, m
NAV_FENCE_CIRCLE_EXCLUSION = 5004           # param1: radius, m
NAV_RALLY_POINT = 5100

# MAV_FRAME (MAVLink common.xml): the global frames PX4 reads fence and rally items in
# (PX4 src/modules/navigator/geofence.cpp insidePolygon, rtl.cpp extractValidSafePointPosition).
FRAME_GLOBAL = 0                  # altitude AMSL
FRAME_GLOBAL_RELATIVE_ALT = 3     # altitude above home
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
ABSOLUTE_ALT_FRAMES = frozenset({FRAME_GLOBAL, FRAME_GLOBAL_INT})
RELATIVE_ALT_FRAMES = frozenset({FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT})
GLOBAL_FRAMES = ABSOLUTE_ALT_FRAMES | RELATIVE_ALT_FRAMES



class PlanItemError(ValueError):
    """A plan item that cannot be used; the message names the item and the reason."""


def item_label(item) -> str:
    return f"item {getattr(item, 'seq', '?')}"


def item_command(item) -> int:
    try:
        return int(item.command)
    except (AttributeError, TypeError, ValueError, OverflowError):
        raise PlanItemError(f"{item_label(item)}: command {getattr(item, 'command', None)!r} is not a number") from None


def item_frame(item) -> int:
    """The item's MAV_FRAME; PlanItemError unless one of the global frames."""
    try:
        frame = int(item.frame)
    except (AttributeError, TypeError, ValueError, OverflowError):
        raise PlanItemError(f"{item_label(item)}: frame {getattr(item, 'frame', None)!r} is not a number") from None
    if frame not in GLOBAL_FRAMES:
        raise PlanItemError(f"{item_label(item)}: frame {frame} is not supported "
                            "(global frames only: 0, 3, 5, 6)")
    return frame


def item_lat_lon_deg(item) -> tuple[float, float]:
    """Latitude and longitude (deg) of the item's x / y (degE7), checked for range."""
    lat, lon = _finite(item, "x"), _finite(item, "y")
    lat_deg, lon_deg = lat / DEG_E7_PER_DEG, lon / DEG_E7_PER_DEG
    if abs(lat_deg) > 90.0:
        raise PlanItemError(f"{item_label(item)}: latitude {lat_deg:g} deg is outside [-90, 90]")
    if abs(lon_deg) > 180.0:
        raise PlanItemError(f"{item_label(item)}: longitude {lon_deg:g} deg is outside [-180, 180]")
    return lat_deg, lon_deg


def item_number(item, field: str) -> float:
    """A finite number from the item's field (param1..param4, z)."""
    return _finite(item, field)


def _finite(item, field: str) -> float:
    try:
        value = float(getattr(item, field))
    except (AttributeError, TypeError, ValueError, OverflowError):
        raise PlanItemError(f"{item_label(item)}: {field} {getattr(item, field, None)!r} is not a number") from None
    if not math.isfinite(value):
        raise PlanItemError(f"{item_label(item)}: {field} is {value}, not a finite number")
    return value
