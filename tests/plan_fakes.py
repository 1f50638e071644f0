"""Plain stand-ins for the plan store's items and plan source (fence and rally plans).

FakeItem has exactly the fields of autopilot/mission's MissionItem; FakePlanSource has its
`get(mission_type) -> plan` and `subscribe(callback(mission_type))`. The builders make fence
and rally items from local north/east offsets (m) around an origin, with the projection the
autopilot uses, so a test can say "a square 40 m on a side" and get degE7 items.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from autopilot.geofence.plan_items import (
    FRAME_GLOBAL, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT, MISSION_TYPE_FENCE, MISSION_TYPE_RALLY,
    NAV_FENCE_CIRCLE_EXCLUSION, NAV_FENCE_CIRCLE_INCLUSION, NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION, NAV_RALLY_POINT,
)


@dataclass(frozen=True)
class FakeItem:
    command: int
    frame: int = FRAME_GLOBAL_INT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0                     # latitude, degE7
    y: float = 0                     # longitude, degE7
    z: float = 0.0                   # altitude, m (in the frame)
    seq: int = 0


@dataclass(frozen=True)
class FakePlan:
    items: tuple


@dataclass
class FakePlanSource:
    plans: dict = field(default_factory=dict)
    callbacks: list = field(default_factory=list)
    gets: int = 0

    def get(self, mission_type: int):
        self.gets += 1
        return self.plans.get(mission_type)

    def subscribe(self, callback) -> None:
        self.callbacks.append(callback)

    def upload(self, mission_type: int, items) -> None:
        self.plans[mission_type] = FakePlan(tuple(_numbered(items)))
        for callback in self.callbacks:
            callback(mission_type)

    def upload_fence(self, items) -> None:
        self.upload(MISSION_TYPE_FENCE, items)

    def upload_rally(self, items) -> None:
        self.upload(MISSION_TYPE_RALLY, items)


def lat_lon_e7(origin, north_m: float, east_m: float) -> tuple[int, int]:
    lat, lon, _ = origin.to_geodetic((north_m, east_m, 0.0))
    return round(lat * 1e7), round(lon * 1e7)


def polygon_items(origin, corners_ne, inclusion: bool = True, frame: int = FRAME_GLOBAL_INT) -> list[FakeItem]:
    command = NAV_FENCE_POLYGON_VERTEX_INCLUSION if inclusion else NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    out = []
    for n, e in corners_ne:
        x, y = lat_lon_e7(origin, n, e)
        out.append(FakeItem(command, frame, param1=float(len(corners_ne)), x=x, y=y))
    return out


def square_items(origin, half_side_m: float, centre_ne=(0.0, 0.0), inclusion: bool = True) -> list[FakeItem]:
    cn, ce = centre_ne
    h = half_side_m
    return polygon_items(origin, [(cn - h, ce - h), (cn - h, ce + h), (cn + h, ce + h), (cn + h, ce - h)], inclusion)


def circle_item(origin, centre_ne, radius_m: float, inclusion: bool = True) -> FakeItem:
    x, y = lat_lon_e7(origin, *centre_ne)
    return FakeItem(NAV_FENCE_CIRCLE_INCLUSION if inclusion else NAV_FENCE_CIRCLE_EXCLUSION, param1=radius_m, x=x, y=y)


def rally_item(origin, north_m: float, east_m: float, alt_m: float = 0.0, relative: bool = True) -> FakeItem:
    x, y = lat_lon_e7(origin, north_m, east_m)
    frame = FRAME_GLOBAL_RELATIVE_ALT_INT if relative else FRAME_GLOBAL
    return FakeItem(NAV_RALLY_POINT, frame, x=x, y=y, z=alt_m)


def _numbered(items):
    for seq, item in enumerate(items):
        yield FakeItem(item.command, item.frame, item.param1, item.param2, item.param3, item.param4,
                       item.x, item.y, item.z, seq)
