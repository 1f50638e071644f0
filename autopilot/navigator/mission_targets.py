"""Where a mission item sends the vehicle, in local NED (pure functions, m).

Items are read through their MAVLink fields (MISSION_ITEM_INT layout): x, y latitude and
longitude in degE7, z the altitude in the item's frame (AMSL in GLOBAL / GLOBAL_INT, above home in
GLOBAL_RELATIVE_ALT / _INT). As PX4's MissionBlock reads them: a takeoff or landing item with
latitude and longitude both 0 means "here", and a NaN altitude keeps the current one.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.items import DEG_E7_PER_DEG

NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_UNLIM = mavlink.MAV_CMD_NAV_LOITER_UNLIM
NAV_LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
NAV_RETURN_TO_LAUNCH = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
NAV_LAND = mavlink.MAV_CMD_NAV_LAND
NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
NAV_DELAY = mavlink.MAV_CMD_NAV_DELAY
DO_JUMP = mavlink.MAV_CMD_DO_JUMP
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
DO_SET_HOME = mavlink.MAV_CMD_DO_SET_HOME

# Items that fly to a position (PX4 MissionBlock::item_contains_position for a multicopter).
POSITION_COMMANDS = frozenset({NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF})
# Waypoints the path may run through without stopping (corners cut inside the acceptance radius).
PASS_THROUGH_COMMANDS = frozenset({NAV_WAYPOINT})

FRAMES_AMSL = frozenset({mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT})
FRAMES_ABOVE_HOME = frozenset({mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})


def flies_to_position(item) -> bool:
    """The item sends the vehicle to a point (MissionItem.has_position: it holds one in x, y)."""
    return item.command in POSITION_COMMANDS


def means_here(item) -> bool:
    """Takeoff and landing items with latitude and longitude both 0 fly from / land at the current point."""
    return item.command in (NAV_TAKEOFF, NAV_LAND) and item.x == 0 and item.y == 0


def altitude_amsl_m(item, home_alt_m: float) -> float:
    """The item's altitude AMSL (m); NaN when it has none or is relative with no home."""
    z = float(item.z)
    if not math.isfinite(z):
        return math.nan
    if item.frame in FRAMES_ABOVE_HOME:
        return home_alt_m + z if math.isfinite(home_alt_m) else math.nan
    return z


def target_ned_m(item, origin, home_alt_m: float, current_ned_m) -> tuple[float, float, float]:
    """The point the item flies to, local NED (m) from the estimator's origin; the current
    north/east for a "here" item, the current down for an item without an altitude."""
    alt_m = altitude_amsl_m(item, home_alt_m)
    if means_here(item):
        north, east = float(current_ned_m[0]), float(current_ned_m[1])
    else:
        local = origin.to_local(item.x / DEG_E7_PER_DEG, item.y / DEG_E7_PER_DEG, origin.alt_m)
        north, east = float(local[0]), float(local[1])
    down = origin.alt_m - alt_m if math.isfinite(alt_m) else float(current_ned_m[2])
    return north, east, down


def acceptance_radius_m(item, default_m: float) -> float:
    """A waypoint's param2 when > 0, else NAV_ACC_RAD (PX4 MissionBlock: item acceptance radius
    when above NAV_EPSILON_POSITION)."""
    r = float(item.param2) if item.command == NAV_WAYPOINT else math.nan
    return r if math.isfinite(r) and r > 0.001 else default_m


def hold_time_s(item) -> float:
    """Seconds to stay at the item once reached: a waypoint's param1, a timed loiter's param1."""
    if item.command in (NAV_WAYPOINT, NAV_LOITER_TIME):
        t = float(item.param1)
        return t if math.isfinite(t) and t > 0.0 else 0.0
    return 0.0


def yaw_rad(item) -> float:
    """The heading the item asks for (param4, deg from north) in rad; NaN: face along the path."""
    if item.command not in (NAV_WAYPOINT, NAV_TAKEOFF, NAV_LAND, NAV_LOITER_TIME):
        return math.nan
    yaw = float(item.param4)
    return math.radians(yaw) if math.isfinite(yaw) else math.nan
