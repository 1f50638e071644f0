"""The fence of a plan: its polygons and circles in the local frame, and how they combine.

    fence = build_fence(items, origin)   # FenceError (a clear reason naming the item) on bad data
    fence.allows(north_m, east_m)        # inside every inclusion area, outside every exclusion area

Combination (PX4 src/modules/navigator/geofence.cpp isInsidePolygonOrCircle, v1.14 and later):
every area must pass, so with several inclusion areas the vehicle must be inside all of them
(their intersection). PX4 up to v1.13 accepted a point inside any one inclusion area; PX4 issue
27099 asks for that back, its pull request 27105 was closed unmerged.
"""
from __future__ import annotations

from dataclasses import dataclass

from autopilot.geofence.geometry import CircleArea, PolygonArea, polygon_problem
from autopilot.geofence.plan_items import (
    NAV_FENCE_CIRCLE_EXCLUSION, NAV_FENCE_CIRCLE_INCLUSION, NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION, NAV_FENCE_RETURN_POINT, PlanItemError, item_command, item_frame,
    item_label, item_lat_lon_deg, item_number,
)

_POLYGON_KINDS = {NAV_FENCE_POLYGON_VERTEX_INCLUSION: True, NAV_FENCE_POLYGON_VERTEX_EXCLUSION: False}
_CIRCLE_KINDS = {NAV_FENCE_CIRCLE_INCLUSION: True, NAV_FENCE_CIRCLE_EXCLUSION: False}
MIN_POLYGON_VERTICES = 3
MAX_FENCE_ITEMS = 64        # PX4 src/modules/dataman/dataman.h DM_KEY_FENCE_POINTS_MAX


class FenceError(ValueError):
    """Fence items that do not make a fence; the message says which item and why."""


@dataclass(frozen=True)
class Fence:
    areas: tuple[PolygonArea | CircleArea, ...] = ()

    @property
    def empty(self) -> bool:
        return not self.areas

    @property
    def has_inclusion(self) -> bool:
        return any(a.inclusion for a in self.areas)

    def allows(self, north_m: float, east_m: float) -> bool:
        for area in self.areas:
            if not area.allows(north_m, east_m):
                return False
        return True

    def ray_hits(self, north_m: float, east_m: float, dir_n: float, dir_e: float) -> list[float]:
        """Distances along a unit direction where the ray meets any area's boundary."""
        hits: list[float] = []
        for area in self.areas:
            hits.extend(area.ray_hits(north_m, east_m, dir_n, dir_e))
        return hits

    def keeping(self, north_m: float, east_m: float) -> tuple["Fence", int]:
        """This fence without the areas that do not allow the point, and how many were dropped."""
        kept = tuple(a for a in self.areas if a.allows(north_m, east_m))
        return Fence(kept), len(self.areas) - len(kept)


def build_fence(items, origin) -> Fence:
    """The fence of a plan's items (consecutive polygon vertices form one polygon) in the local
    frame of origin (LocalOrigin). Return points are skipped, as PX4 does."""
    items = tuple(items)
    if len(items) > MAX_FENCE_ITEMS:
        raise FenceError(f"{len(items)} fence items, at most {MAX_FENCE_ITEMS} are held (as PX4)")
    areas: list[PolygonArea | CircleArea] = []
    i = 0
    try:
        while i < len(items):
            command = item_command(items[i])
            if command == NAV_FENCE_RETURN_POINT:
                i += 1
            elif command in _CIRCLE_KINDS:
                areas.append(_circle(items[i], origin, _CIRCLE_KINDS[command]))
                i += 1
            elif command in _POLYGON_KINDS:
                polygon, used = _polygon(items, i, origin, _POLYGON_KINDS[command])
                areas.append(polygon)
                i += used
            else:
                raise FenceError(f"{item_label(items[i])}: command {command} is not a fence item")
    except PlanItemError as error:
        raise FenceError(str(error)) from None
    return Fence(tuple(areas))


def _circle(item, origin, inclusion: bool) -> CircleArea:
    item_frame(item)
    radius_m = item_number(item, "param1")
    if radius_m <= 0.0:
        raise FenceError(f"circle at {item_label(item)}: radius {radius_m:g} m must be above 0")
    north_m, east_m = _local(item, origin)
    return CircleArea(inclusion, north_m, east_m, radius_m)


def _polygon(items, start: int, origin, inclusion: bool) -> tuple[PolygonArea, int]:
    first = items[start]
    where = f"polygon at {item_label(first)}"
    count_value = item_number(first, "param1")
    count = round(count_value)
    if abs(count_value - count) > 1e-3 or count < MIN_POLYGON_VERTICES:
        raise FenceError(f"{where}: vertex count {count_value:g} must be a whole number >= {MIN_POLYGON_VERTICES}")
    if start + count > len(items):
        raise FenceError(f"{where}: {count} vertices announced, {len(items) - start} items left")
    north, east = [], []
    for item in items[start:start + count]:
        if item_command(item) != item_command(first) or round(item_number(item, "param1")) != count:
            raise FenceError(f"{where}: {item_label(item)} is not one of its {count} vertices "
                             "(same command and vertex count expected)")
        item_frame(item)
        n, e = _local(item, origin)
        north.append(n)
        east.append(e)
    problem = polygon_problem(tuple(north), tuple(east))
    if problem is not None:
        raise FenceError(f"{where}: {problem}")
    return PolygonArea(inclusion, tuple(north), tuple(east)), count


def _local(item, origin) -> tuple[float, float]:
    lat_deg, lon_deg = item_lat_lon_deg(item)
    try:
        ned = origin.to_local(lat_deg, lon_deg, origin.alt_m)
    except ValueError as error:
        raise FenceError(f"{item_label(item)}: {error}") from None
    return float(ned[0]), float(ned[1])
