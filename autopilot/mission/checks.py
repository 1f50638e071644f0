"""What an uploaded item and a whole plan must satisfy, and the MAV_MISSION_RESULT of each refusal.

The frame and command tables are PX4's (src/modules/mavlink/mavlink_mission.cpp,
parse_mavlink_mission_item), restricted to the commands this vehicle flies: an item in a global
frame must be a positional command, one in frame MISSION a command without a position; a frame
other than those is MAV_MISSION_UNSUPPORTED_FRAME, a command the frame does not take
MAV_MISSION_UNSUPPORTED, and a command of another plan type (a fence vertex in a mission) PX4's
MAV_MISSION_ERROR (handle_mission_item_both, "check_failed"). A legacy MISSION_ITEM may not use
the _INT frames (PX4 takes them only in int mode). Values PX4 leaves to its feasibility checker
are refused here with the result naming the parameter (INVALID_PARAM1 .. INVALID_PARAM7): a
latitude beyond +-90 deg, a longitude beyond +-180 deg, an altitude that is not finite or outside
the bounds below, a DO_JUMP to an item that is not in the mission, a negative time or radius. A
fence polygon needs at least 3 vertices (PX4: "Fence: too few vertices", MAV_MISSION_ERROR), and
every vertex of one polygon must give the same count, the polygon's vertices one after another.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.items import FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT, FRAME_MISSION, MissionItem

M = mavlink
MISSION, FENCE, RALLY = M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY
MISSION_TYPES = (MISSION, FENCE, RALLY)
TYPE_NAMES = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}

# Items per plan: PX4's dataman sizes (src/modules/dataman/dataman.h, DM_KEY_FENCE_POINTS_MAX 64,
# DM_KEY_SAFE_POINTS_MAX 32; missions DM_KEY_WAYPOINTS_OFFBOARD_0_MAX = CONFIG_NUM_MISSION_ITMES_SUPPORTED,
# default 500 in src/modules/dataman/Kconfig). More is MAV_MISSION_NO_SPACE (PX4 handle_mission_count).
MAX_ITEMS = {MISSION: 500, FENCE: 64, RALLY: 32}

ALT_AMSL_MIN_M = -500.0          # below the Dead Sea shore (-430 m), as MAV_CMD_NAV_TAKEOFF's bound
ALT_AMSL_MAX_M = 10000.0         # above any airfield (highest ~4400 m) plus a multirotor's ceiling
ALT_ABOVE_HOME_MAX_M = 10000.0   # |altitude above home| for the relative frames
LAT_MAX_DEG, LON_MAX_DEG = 90.0, 180.0
MIN_POLYGON_VERTICES = 3         # PX4 handle_mission_item_both: "Fence: too few vertices"

# commands each plan type takes, in a global frame (with a position) and in frame MISSION
POSITION_COMMANDS = {
    MISSION: frozenset({M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME,
                        M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF}),
    FENCE: frozenset({M.MAV_CMD_NAV_FENCE_RETURN_POINT, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                      M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                      M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION}),
    RALLY: frozenset({M.MAV_CMD_NAV_RALLY_POINT}),
}
MISSION_FRAME_COMMANDS = {
    MISSION: frozenset({M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_DELAY, M.MAV_CMD_DO_JUMP,
                        M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_DO_SET_HOME}),
    FENCE: frozenset(),
    RALLY: frozenset(),
}
POLYGON_VERTICES = frozenset({M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                              M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION})
CIRCLES = frozenset({M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION})
LEGACY_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_MISSION, M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
SPEED_NO_CHANGE, SPEED_DEFAULT = -1.0, -2.0   # DO_CHANGE_SPEED param2 (MAVLink common.xml)
DELAY_UNTIL_TIME = -1.0                       # NAV_DELAY param1: wait for param2-4 (hour, minute, second)


@dataclass(frozen=True)
class Refusal:
    result: int      # MAV_MISSION_RESULT for the MISSION_ACK
    reason: str      # for the STATUSTEXT


def type_name(mission_type: int) -> str:
    return TYPE_NAMES.get(mission_type, f"type {mission_type}")


def check_count(mission_type: int, count: int) -> Refusal | None:
    """A MISSION_COUNT: a plan type this vehicle keeps, within its item limit."""
    if mission_type not in MISSION_TYPES:
        return Refusal(M.MAV_MISSION_UNSUPPORTED, f"mission type {mission_type} is not supported")
    limit = MAX_ITEMS[mission_type]
    if count > limit:
        return Refusal(M.MAV_MISSION_NO_SPACE, f"{type_name(mission_type)}: {count} items, at most {limit}")
    return None


def check_legacy_frame(frame: int) -> Refusal | None:
    """A legacy MISSION_ITEM carries floats: the _INT frames make no sense there (PX4 float mode)."""
    if frame in LEGACY_FRAMES:
        return None
    return Refusal(M.MAV_MISSION_UNSUPPORTED_FRAME, f"frame {frame} is not supported in MISSION_ITEM")


def check_item(item: MissionItem, count: int) -> Refusal | None:
    """One item of a plan of `count` items (its type is item.mission_type)."""
    where = f"{type_name(item.mission_type)} item {item.seq}"
    refusal = _frame_and_command(item, where)
    if refusal is None and item.frame != FRAME_MISSION:
        refusal = _position(item, where)
    if refusal is None:
        refusal = _params(item, count, where)
    return refusal


def check_plan(mission_type: int, items: Sequence[MissionItem]) -> Refusal | None:
    """The whole plan: numbered 0..n-1, of its type, every item valid, fence polygons complete."""
    refusal = check_count(mission_type, len(items))
    if refusal is not None:
        return refusal
    for k, item in enumerate(items):
        if item.seq != k or item.mission_type != mission_type:
            return Refusal(M.MAV_MISSION_INVALID_SEQUENCE, f"{type_name(mission_type)} item {k}: has seq "
                                                           f"{item.seq}, type {item.mission_type}")
        refusal = check_item(item, len(items))
        if refusal is not None:
            return refusal
    return _polygons(items)


def _frame_and_command(item: MissionItem, where: str) -> Refusal | None:
    frame, command, mission_type = item.frame, item.command, item.mission_type
    if frame in (FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT):
        table = POSITION_COMMANDS
    elif frame == FRAME_MISSION:
        table = MISSION_FRAME_COMMANDS
    else:
        return Refusal(M.MAV_MISSION_UNSUPPORTED_FRAME, f"{where}: frame {frame} is not supported")
    if command in table.get(mission_type, ()):
        return None
    if any(command in commands for commands in table.values()):
        return Refusal(M.MAV_MISSION_ERROR, f"{where}: command {command} belongs to another plan type")
    return Refusal(M.MAV_MISSION_UNSUPPORTED, f"{where}: command {command} is not supported in frame {frame}")


def _position(item: MissionItem, where: str) -> Refusal | None:
    """Latitude, longitude and altitude: above home in GLOBAL_RELATIVE_ALT_INT, else AMSL."""
    if not abs(item.lat_deg) <= LAT_MAX_DEG:
        return Refusal(M.MAV_MISSION_INVALID_PARAM5_X, f"{where}: latitude {item.lat_deg:.7f} deg is not valid")
    if not abs(item.lon_deg) <= LON_MAX_DEG:
        return Refusal(M.MAV_MISSION_INVALID_PARAM6_Y, f"{where}: longitude {item.lon_deg:.7f} deg is not valid")
    if item.frame == FRAME_GLOBAL_RELATIVE_ALT_INT:
        ok, bounds = abs(item.z) <= ALT_ABOVE_HOME_MAX_M, f"+-{ALT_ABOVE_HOME_MAX_M:.0f} m above home"
    else:
        ok, bounds = ALT_AMSL_MIN_M <= item.z <= ALT_AMSL_MAX_M, f"[{ALT_AMSL_MIN_M:.0f}, {ALT_AMSL_MAX_M:.0f}] m AMSL"
    if not ok:     # NaN fails both comparisons
        return Refusal(M.MAV_MISSION_INVALID_PARAM7, f"{where}: altitude {item.z} m outside {bounds}")
    return None


def _whole(value: float, lo: int, hi: int) -> bool:
    return math.isfinite(value) and float(value).is_integer() and lo <= value <= hi


def _finite_or_nan(value: float) -> bool:
    return not math.isinf(value)


def _params(item: MissionItem, count: int, where: str) -> Refusal | None:
    """The parameter checks of each command: (param number, test, what it must be)."""
    c, p1, p2, p4 = item.command, item.param1, item.param2, item.param4
    rules: tuple = ()
    if c == M.MAV_CMD_NAV_WAYPOINT:
        rules = ((1, math.isfinite(p1) and p1 >= 0.0, "hold time s >= 0"),
                 (2, math.isfinite(p2) and p2 >= 0.0, "acceptance radius m >= 0"),
                 (4, _finite_or_nan(p4), "yaw deg or NaN"))
    elif c in (M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF):
        rules = ((4, _finite_or_nan(p4), "yaw deg or NaN"),)
    elif c == M.MAV_CMD_NAV_LOITER_TIME:
        rules = ((1, math.isfinite(p1) and p1 >= 0.0, "loiter time s >= 0"),)
    elif c == M.MAV_CMD_NAV_DELAY:
        rules = ((1, math.isfinite(p1) and (p1 >= 0.0 or p1 == DELAY_UNTIL_TIME), "delay s >= 0 or -1"),)
    elif c == M.MAV_CMD_DO_JUMP:
        rules = ((1, _whole(p1, 0, count - 1), f"the index of an item of the mission (0..{count - 1})"),
                 (2, _whole(p2, 0, 0xFFFF), "a repeat count 0..65535"))
    elif c == M.MAV_CMD_DO_CHANGE_SPEED:
        rules = ((2, math.isfinite(p2) and (p2 >= 0.0 or p2 in (SPEED_NO_CHANGE, SPEED_DEFAULT)),
                  "speed m/s >= 0, -1 (no change) or -2 (default)"),)
    elif c == M.MAV_CMD_DO_SET_HOME and p1 != 1.0:     # param1 1: home here; else param5-7 the location AMSL
        return _position(item, where)
    elif c in POLYGON_VERTICES:
        if not _whole(p1, MIN_POLYGON_VERTICES, MAX_ITEMS[FENCE]):
            return Refusal(M.MAV_MISSION_ERROR, f"{where}: polygon vertex count {p1} must be a whole number "
                                                f">= {MIN_POLYGON_VERTICES}")
    elif c in CIRCLES:
        rules = ((1, math.isfinite(p1) and p1 > 0.0, "circle radius m > 0"),)
    for number, ok, what in rules:
        if not ok:
            value = (item.param1, item.param2, item.param3, item.param4)[number - 1]
            return Refusal(getattr(M, f"MAV_MISSION_INVALID_PARAM{number}"), f"{where}: param{number} {value} "
                                                                            f"must be {what}")
    return None


def _polygons(items: Sequence[MissionItem]) -> Refusal | None:
    """Each fence polygon: its vertices one after another, all giving the same count."""
    remaining, polygon = 0, None
    for item in items:
        if item.command in POLYGON_VERTICES:
            if remaining == 0:
                polygon, remaining = item, int(item.param1)
            elif item.command != polygon.command or item.param1 != polygon.param1:
                return Refusal(M.MAV_MISSION_ERROR, f"fence item {item.seq}: vertex of another polygon before "
                                                    f"the polygon at item {polygon.seq} is complete")
            remaining -= 1
        elif remaining:
            return _incomplete(polygon, remaining)
    return _incomplete(polygon, remaining) if remaining else None


def _incomplete(polygon: MissionItem, remaining: int) -> Refusal:
    n = int(polygon.param1)
    return Refusal(M.MAV_MISSION_ERROR, f"fence: the polygon at item {polygon.seq} has {n - remaining} of {n} "
                                        "vertices")
