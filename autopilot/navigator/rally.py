"""Rally points and where a Return goes: home, or the closest rally point when it is nearer.

    points = rally_points(items, origin)          # RallyError naming the item on bad data
    dest = return_destination(pos_ned_m, home_ned_m, points)   # ReturnDestination

PX4 (src/modules/navigator/rtl.cpp findRtlDestination / findClosestSafePoint, RTL_TYPE 0): the
destination is home unless a rally point is closer to the vehicle than home by more than
MIN_DIST_THRESHOLD; rally points within MAX_DIST_FROM_HOME of home are not considered. A rally
point's altitude is AMSL in the global frames and above home in the relative ones
(extractValidSafePointPosition), so its local down is computed against the current home. Local
NED, m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.geofence.plan_items import (
    NAV_RALLY_POINT, RELATIVE_ALT_FRAMES, PlanItemError, item_command, item_frame, item_label,
    item_lat_lon_deg, item_number,
)

MIN_DIST_THRESHOLD_M = 2.0          # PX4 rtl.cpp MIN_DIST_THRESHOLD
MAX_DIST_FROM_HOME_M = 10.0         # PX4 rtl.cpp MAX_DIST_FROM_HOME_FOR_LAND_APPROACHES
NULL_ISLAND_DEG = 1e-12             # PX4 rtl.cpp NULL_ISLAND_THRESHOLD_DEG: 0, 0 is no location
MAX_RALLY_POINTS = 32               # PX4 src/modules/dataman/dataman.h DM_KEY_SAFE_POINTS_MAX


class RallyError(ValueError):
    """Rally items that cannot be used; the message names the item and the reason."""


@dataclass(frozen=True)
class RallyPoint:
    seq: int
    north_m: float
    east_m: float
    alt_m: float                    # AMSL, or above home when relative
    relative_alt: bool

    def down_m(self, origin_alt_m: float, home_down_m: float) -> float:
        """Local down of the point: against home when its altitude is relative."""
        return home_down_m - self.alt_m if self.relative_alt else origin_alt_m - self.alt_m


@dataclass(frozen=True)
class RallyPoints:
    points: tuple[RallyPoint, ...] = ()
    origin_alt_m: float = 0.0       # AMSL of the local frame's origin


@dataclass(frozen=True)
class ReturnDestination:
    ned_m: tuple[float, float, float]
    rally_seq: int | None           # None: home

    @property
    def label(self) -> str:
        return "home" if self.rally_seq is None else f"rally point {self.rally_seq}"


NO_RALLY_POINTS = RallyPoints()


def rally_points(items, origin) -> RallyPoints:
    """The rally points of a plan's items in the local frame of origin (LocalOrigin)."""
    items = tuple(items)
    if len(items) > MAX_RALLY_POINTS:
        raise RallyError(f"{len(items)} rally points, at most {MAX_RALLY_POINTS} are held (as PX4)")
    points = []
    for item in items:
        try:
            command = item_command(item)
            if command != NAV_RALLY_POINT:
                raise RallyError(f"{item_label(item)}: command {command} is not a rally point ({NAV_RALLY_POINT})")
            frame = item_frame(item)
            lat_deg, lon_deg = item_lat_lon_deg(item)
            alt_m = item_number(item, "z")
        except PlanItemError as error:
            raise RallyError(str(error)) from None
        if abs(lat_deg) < NULL_ISLAND_DEG and abs(lon_deg) < NULL_ISLAND_DEG:
            raise RallyError(f"{item_label(item)}: latitude and longitude 0 are no location")
        try:
            ned = origin.to_local(lat_deg, lon_deg, origin.alt_m)
        except ValueError as error:
            raise RallyError(f"{item_label(item)}: {error}") from None
        points.append(RallyPoint(int(getattr(item, "seq", len(points))), float(ned[0]), float(ned[1]),
                                 alt_m, frame in RELATIVE_ALT_FRAMES))
    return RallyPoints(tuple(points), float(origin.alt_m))


def return_destination(pos_ned_m, home_ned_m, rally: RallyPoints) -> ReturnDestination:
    """Home, or the closest rally point when it is nearer than home (PX4 RTL_TYPE 0)."""
    home = (float(home_ned_m[0]), float(home_ned_m[1]), float(home_ned_m[2]))
    best: RallyPoint | None = None
    best_m = math.hypot(home[0] - pos_ned_m[0], home[1] - pos_ned_m[1])
    for p in rally.points:
        if math.hypot(p.north_m - home[0], p.east_m - home[1]) <= MAX_DIST_FROM_HOME_M:
            continue
        dist_m = math.hypot(p.north_m - pos_ned_m[0], p.east_m - pos_ned_m[1])
        if dist_m + MIN_DIST_THRESHOLD_M < best_m:
            best, best_m = p, dist_m
    if best is None:
        return ReturnDestination(home, None)
    return ReturnDestination((best.north_m, best.east_m, best.down_m(rally.origin_alt_m, home[2])), best.seq)
