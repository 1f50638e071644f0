"""Reading plans from files: a QGroundControl .plan (JSON: mission, geofence, rally points) or a
waypoint file ("QGC WPL 110" text, what MAVProxy's `wp save` and QGroundControl's export write).

Both give PlanItem rows in MISSION_ITEM_INT terms (latitude / longitude in degE7 for global
frames), numbered from 0 per plan type, ready to upload. Sources for the layouts:
QGroundControl's plan file format (docs "Plan File Format": fileType "Plan", mission.items of
SimpleItem with params[7], ComplexItem with TransectStyleComplexItem.Items, geoFence.polygons /
circles, rallyPoints.points) and MAVLink's waypoint file format (mavlink.io "File Formats":
"QGC WPL 110", tab-separated INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 X Y Z AUTOCONTINUE).
A file that does not parse gives PlanFileError with the line or item at fault.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

M = mavlink
GLOBAL_FRAMES = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_INT,
                           M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                           M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
WPL_HEADER = "QGC WPL 110"
MAX_PLAN_FILE_BYTES = 16 * 1024 * 1024   # a survey of tens of thousands of items is still far below


class PlanFileError(ValueError):
    """The file is not a plan this reader understands; the message says where."""


@dataclass(frozen=True)
class PlanItem:
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int            # latitude degE7 (global frames), else the raw value
    y: int            # longitude degE7 (global frames)
    z: float          # altitude, m, in the frame's reference
    autocontinue: int = 1


@dataclass
class Plan:
    mission: list[PlanItem] = field(default_factory=list)
    fence: list[PlanItem] = field(default_factory=list)
    rally: list[PlanItem] = field(default_factory=list)


def load_plan(path: str | Path) -> Plan:
    """A .plan or a waypoint file, told apart by content (JSON object or the WPL header)."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_PLAN_FILE_BYTES:
            raise PlanFileError(f"{path}: larger than {MAX_PLAN_FILE_BYTES} bytes")
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanFileError(f"{path}: cannot read: {exc}") from None
    if text.lstrip().startswith("{"):
        return parse_qgc_plan(text, str(path))
    return Plan(mission=parse_waypoint_file(text, str(path)))


# ----- QGroundControl .plan ------------------------------------------------------------------
def parse_qgc_plan(text: str, where: str = "plan") -> Plan:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanFileError(f"{where}: not JSON: {exc}") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise PlanFileError(f'{where}: not a QGroundControl plan (fileType is not "Plan")')
    plan = Plan()
    mission = doc.get("mission") or {}
    plan.mission = _mission_items(_as_list(mission.get("items", []), f"{where}: mission.items"), where)
    plan.fence = _fence_items(doc.get("geoFence") or {}, where)
    plan.rally = _rally_items(doc.get("rallyPoints") or {}, where)
    return plan


def _as_list(value, what: str) -> list:
    if not isinstance(value, list):
        raise PlanFileError(f"{what} must be a list")
    return value


def _number(value, what: str) -> float:
    """A JSON number; null is NaN (QGroundControl writes null for NaN parameters)."""
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PlanFileError(f"{what}: {value!r} is not a number")
    return float(value)


def _deg_e7(value: float, limit: float, what: str) -> int:
    if not math.isfinite(value) or abs(value) > limit:
        raise PlanFileError(f"{what}: {value} is not a valid coordinate")
    return int(round(value * 1e7))


def _simple_item(entry: dict, where: str) -> tuple[PlanItem, int | None]:
    """One SimpleItem -> (PlanItem, its doJumpId)."""
    if not isinstance(entry, dict):
        raise PlanFileError(f"{where}: {entry!r} is not an item object")
    params = _as_list(entry.get("params"), f"{where}: params")
    if len(params) != 7:
        raise PlanFileError(f"{where}: params has {len(params)} values, not 7")
    p = [_number(v, f"{where}: params[{i}]") for i, v in enumerate(params)]
    command, frame = entry.get("command"), entry.get("frame")
    if not isinstance(command, int) or not isinstance(frame, int):
        raise PlanFileError(f"{where}: command and frame must be integers")
    if frame in GLOBAL_FRAMES and math.isfinite(p[4]) and math.isfinite(p[5]):
        x, y = _deg_e7(p[4], 90.0, f"{where}: latitude"), _deg_e7(p[5], 180.0, f"{where}: longitude")
    else:
        x = y = 0
    item = PlanItem(frame, command, p[0], p[1], p[2], p[3], x, y, p[6], 1 if entry.get("autoContinue", True) else 0)
    jump_id = entry.get("doJumpId")
    return item, jump_id if isinstance(jump_id, int) else None


def _mission_items(entries: list, where: str) -> list[PlanItem]:
    items: list[PlanItem] = []
    jump_ids: dict[int, int] = {}
    for n, entry in enumerate(entries):
        here = f"{where}: mission item {n + 1}"
        if isinstance(entry, dict) and entry.get("type") == "ComplexItem":
            inner = (entry.get("TransectStyleComplexItem") or {}).get("Items")
            if inner is None:
                raise PlanFileError(f"{here}: complex item {entry.get('complexItemType')!r} has no "
                                    "TransectStyleComplexItem.Items (only surveys and corridor scans are read)")
            sub = _as_list(inner, f"{here}: Items")
        else:
            sub = [entry]
        for k, simple in enumerate(sub):
            item, jump_id = _simple_item(simple, here if len(sub) == 1 else f"{here}.{k + 1}")
            if jump_id is not None:
                jump_ids.setdefault(jump_id, len(items))
            items.append(item)
    # QGroundControl's DO_JUMP names its target by doJumpId; on the vehicle it is the item's index
    for index, item in enumerate(items):
        if item.command == M.MAV_CMD_DO_JUMP:
            target = jump_ids.get(int(item.param1)) if math.isfinite(item.param1) else None
            if target is None:
                raise PlanFileError(f"{where}: DO_JUMP (item {index + 1}) to doJumpId {item.param1:g}, which no item has")
            items[index] = replace(item, param1=float(target))
    return items


def _fence_items(fence: dict, where: str) -> list[PlanItem]:
    items: list[PlanItem] = []
    for n, poly in enumerate(_as_list(fence.get("polygons", []), f"{where}: geoFence.polygons")):
        here = f"{where}: fence polygon {n + 1}"
        vertices = _as_list(poly.get("polygon") if isinstance(poly, dict) else None, f"{here}: polygon")
        command = (M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if poly.get("inclusion", True)
                   else M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        for vertex in vertices:
            lat, lon = _lat_lon(vertex, here)
            items.append(PlanItem(M.MAV_FRAME_GLOBAL, command, float(len(vertices)), 0.0, 0.0, 0.0, lat, lon, 0.0))
    for n, circ in enumerate(_as_list(fence.get("circles", []), f"{where}: geoFence.circles")):
        here = f"{where}: fence circle {n + 1}"
        body = circ.get("circle") if isinstance(circ, dict) else None
        if not isinstance(body, dict):
            raise PlanFileError(f"{here}: no circle object")
        lat, lon = _lat_lon(body.get("center"), here)
        radius = _number(body.get("radius"), f"{here}: radius")
        command = (M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if circ.get("inclusion", True)
                   else M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
        items.append(PlanItem(M.MAV_FRAME_GLOBAL, command, radius, 0.0, 0.0, 0.0, lat, lon, 0.0))
    return items


def _rally_items(rally: dict, where: str) -> list[PlanItem]:
    items = []
    for n, point in enumerate(_as_list(rally.get("points", []), f"{where}: rallyPoints.points")):
        here = f"{where}: rally point {n + 1}"
        if not isinstance(point, list) or len(point) != 3:
            raise PlanFileError(f"{here}: {point!r} is not [lat, lon, alt]")
        lat, lon = _lat_lon(point[:2], here)
        alt = _number(point[2], f"{here}: altitude")
        items.append(PlanItem(M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_RALLY_POINT, 0.0, 0.0, 0.0, 0.0,
                              lat, lon, alt))
    return items


def _lat_lon(pair, where: str) -> tuple[int, int]:
    if not isinstance(pair, list) or len(pair) < 2:
        raise PlanFileError(f"{where}: {pair!r} is not [lat, lon]")
    return (_deg_e7(_number(pair[0], f"{where}: latitude"), 90.0, f"{where}: latitude"),
            _deg_e7(_number(pair[1], f"{where}: longitude"), 180.0, f"{where}: longitude"))


# ----- waypoint files (QGC WPL 110) ---------------------------------------------------------
def parse_waypoint_file(text: str, where: str = "waypoints") -> list[PlanItem]:
    """Every line after the header is one item, uploaded as it is (as MAVProxy's `wp load` does
    for PX4: line 0 is an item like the others)."""
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines or not lines[0].strip().startswith(WPL_HEADER):
        raise PlanFileError(f'{where}: first line is not "{WPL_HEADER}"')
    items = []
    for number, line in enumerate(lines[1:], start=2):
        fields_ = line.split()
        if len(fields_) != 12:
            raise PlanFileError(f"{where}: line {number}: {len(fields_)} fields, not 12")
        try:
            frame, command = int(fields_[2]), int(fields_[3])
            p1, p2, p3, p4, lat, lon, alt = (float(v) for v in fields_[4:11])
            autocontinue = int(fields_[11])
        except ValueError as exc:
            raise PlanFileError(f"{where}: line {number}: {exc}") from None
        if frame in GLOBAL_FRAMES:
            x, y = _deg_e7(lat, 90.0, f"{where}: line {number}: latitude"), _deg_e7(lon, 180.0, f"{where}: line {number}: longitude")
        else:
            x, y = int(lat), int(lon)
        items.append(PlanItem(frame, command, p1, p2, p3, p4, x, y, alt, autocontinue))
    return items
