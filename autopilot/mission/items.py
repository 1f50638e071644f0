"""MissionItem: one item of a plan (mission, geofence or rally points) as the vehicle keeps it.

The fields are MISSION_ITEM_INT's (MAVLink common.xml). Whatever message carried an item, the
vehicle keeps a global position as integers: latitude and longitude in degE7 (x, y) and the
altitude in metres (z) in the item's frame, AMSL for GLOBAL_INT, above home for
GLOBAL_RELATIVE_ALT_INT. The float frames GLOBAL and GLOBAL_RELATIVE_ALT are kept as their _INT
twins (the numbers are the same, only x and y are integers now), as PX4 sends them back in INT
mode (PX4 src/modules/mavlink/mavlink_mission.cpp, format_mavlink_mission_item). Items in frame
MISSION keep x and y as they came (MISSION_ITEM_INT's integers), except the commands whose
param5/param6 are a latitude and longitude (DO_SET_HOME), which are degE7 like any position.

A legacy MISSION_ITEM's float x and y are converted at once; a value with no int32 form (NaN,
infinite, beyond the int32 range) becomes INT32_MAX, MAVLink's "no value" for an int parameter,
which is never a valid latitude or longitude (214.7 deg), so the item checks (checks.py) refuse
it where a position is needed. On the way back, INT32_MAX becomes NaN again.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

INT32_MAX = 2**31 - 1
INT32_MIN = -(2**31)
DEG_E7_PER_DEG = 1e7

FRAME_GLOBAL = mavlink.MAV_FRAME_GLOBAL                                  # 0: float lat/lon, alt AMSL
FRAME_MISSION = mavlink.MAV_FRAME_MISSION                                # 2: no position
FRAME_GLOBAL_RELATIVE_ALT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT        # 3: float lat/lon, alt above home
FRAME_GLOBAL_INT = mavlink.MAV_FRAME_GLOBAL_INT                          # 5: degE7, alt AMSL
FRAME_GLOBAL_RELATIVE_ALT_INT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT  # 6: degE7, alt above home

POSITION_FRAMES = (FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT)       # what the vehicle keeps
_INT_TWIN = {FRAME_GLOBAL: FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT: FRAME_GLOBAL_RELATIVE_ALT_INT}
_FLOAT_TWIN = {v: k for k, v in _INT_TWIN.items()}
LATLON_PARAM_COMMANDS = frozenset({mavlink.MAV_CMD_DO_SET_HOME})   # param5/6 lat/lon in frame MISSION


def holds_position(frame: int, command: int) -> bool:
    """True if x and y are a latitude and longitude (degE7 as kept)."""
    return frame in POSITION_FRAMES or frame in _INT_TWIN or command in LATLON_PARAM_COMMANDS


def _whole_or_unset(value: float, scale: float) -> int:
    """value * scale rounded to an int32; INT32_MAX when it has no such form."""
    if not math.isfinite(value):
        return INT32_MAX
    scaled = round(value * scale)
    return scaled if INT32_MIN <= scaled <= INT32_MAX else INT32_MAX


def _float_or_nan(value: int, scale: float) -> float:
    return math.nan if value == INT32_MAX else value / scale


@dataclass(frozen=True)
class MissionItem:
    seq: int
    frame: int               # MAV_FRAME, as kept: GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT or MISSION
    command: int             # MAV_CMD
    current: int             # 1: the item flown next (downloads set it from the mission's progress)
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int                   # latitude degE7 where the item holds a position (holds_position); raw otherwise
    y: int                   # longitude degE7 likewise
    z: float                 # altitude, m, in the item's frame (AMSL for GLOBAL_INT, above home for *RELATIVE_ALT*)
    mission_type: int        # MAV_MISSION_TYPE

    @property
    def lat_deg(self) -> float:
        return self.x / DEG_E7_PER_DEG

    @property
    def lon_deg(self) -> float:
        return self.y / DEG_E7_PER_DEG

    @property
    def has_position(self) -> bool:
        return holds_position(self.frame, self.command)

    @classmethod
    def from_mission_item_int(cls, msg) -> "MissionItem":
        """A MISSION_ITEM_INT as kept (a float frame becomes its _INT twin, x and y unchanged)."""
        return cls(msg.seq, _INT_TWIN.get(msg.frame, msg.frame), msg.command, msg.current, msg.autocontinue,
                   float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4), int(msg.x),
                   int(msg.y), float(msg.z), getattr(msg, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION))

    @classmethod
    def from_mission_item(cls, msg) -> "MissionItem":
        """A legacy MISSION_ITEM: float degrees become degE7 where the item holds a position."""
        scale = DEG_E7_PER_DEG if holds_position(msg.frame, msg.command) else 1.0
        return cls(msg.seq, _INT_TWIN.get(msg.frame, msg.frame), msg.command, msg.current, msg.autocontinue,
                   float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4),
                   _whole_or_unset(msg.x, scale), _whole_or_unset(msg.y, scale), float(msg.z),
                   getattr(msg, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION))

    def to_mission_item_int(self, encoder, target_system: int, target_component: int):
        return encoder.mission_item_int_encode(
            target_system, target_component, self.seq, self.frame, self.command, self.current, self.autocontinue,
            self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z, self.mission_type)

    def to_mission_item(self, encoder, target_system: int, target_component: int):
        """The legacy MISSION_ITEM (float frames, degrees), as PX4 answers a MISSION_REQUEST."""
        scale = DEG_E7_PER_DEG if self.has_position else 1.0
        return encoder.mission_item_encode(
            target_system, target_component, self.seq, _FLOAT_TWIN.get(self.frame, self.frame), self.command,
            self.current, self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            _float_or_nan(self.x, scale), _float_or_nan(self.y, scale), self.z, self.mission_type)
