"""Fence and rally items -> local-frame geometry; bad items refused with a clear reason naming
the item (never an exception of another kind)."""
from __future__ import annotations

import dataclasses
import math

import pytest

from autopilot.estimator.local_frame import LocalOrigin
from autopilot.geofence.fence import FenceError, build_fence
from autopilot.geofence.plan_items import (
    FRAME_GLOBAL_RELATIVE_ALT, NAV_FENCE_POLYGON_VERTEX_INCLUSION, NAV_FENCE_RETURN_POINT, NAV_RALLY_POINT,
)
from autopilot.navigator.rally import RallyError, rally_points, return_destination
from plan_fakes import FakeItem, circle_item, lat_lon_e7, polygon_items, rally_item, square_items

ORIGIN = LocalOrigin(47.397742, 8.545594, 488.0)
PROJECTION_TOL_M = 0.02     # degE7 rounding (1.1 cm of latitude) and the projection round trip


def test_square_items_become_a_square_in_the_local_frame():
    fence = build_fence(square_items(ORIGIN, 20.0, centre_ne=(30.0, -10.0)), ORIGIN)
    (area,) = fence.areas
    assert area.inclusion
    assert max(area.north_m) == pytest.approx(50.0, abs=PROJECTION_TOL_M), area.north_m
    assert min(area.east_m) == pytest.approx(-30.0, abs=PROJECTION_TOL_M), area.east_m
    assert fence.allows(30.0, -10.0) and not fence.allows(51.0, -10.0)


def test_consecutive_polygons_and_circles_with_a_return_point_skipped():
    items = (square_items(ORIGIN, 50.0) + [FakeItem(NAV_FENCE_RETURN_POINT, x=473977420, y=85455940)]
             + polygon_items(ORIGIN, [(10.0, 10.0), (10.0, 20.0), (20.0, 15.0)], inclusion=False)
             + [circle_item(ORIGIN, (-20.0, 0.0), 5.0, inclusion=False)])
    fence = build_fence(items, ORIGIN)
    assert [(type(a).__name__, a.inclusion) for a in fence.areas] == [
        ("PolygonArea", True), ("PolygonArea", False), ("CircleArea", False)]
    assert not fence.allows(13.0, 15.0), "inside the exclusion triangle"
    assert not fence.allows(-20.0, 1.0), "inside the exclusion circle"
    assert fence.allows(0.0, 0.0)


def _replace(items, index, **changes):
    out = list(items)
    out[index] = dataclasses.replace(out[index], **changes)
    return out


SQUARE = square_items(ORIGIN, 20.0)


@pytest.mark.parametrize("items, words", [
    (_replace(SQUARE, 2, x=math.nan), "x is nan"),
    (_replace(SQUARE, 1, y=float("inf")), "y is inf"),
    (_replace(SQUARE, 0, x=950_000_000), "latitude 95 deg"),
    (_replace(SQUARE, 3, y=-1_900_000_000), "longitude -190 deg"),
    ([dataclasses.replace(i, param1=2.0) for i in SQUARE[:2]], "vertex count 2"),
    ([dataclasses.replace(i, param1=math.nan) for i in SQUARE], "param1 is nan"),
    (SQUARE[:3], "4 vertices announced, 3 items left"),
    (_replace(SQUARE, 2, param1=5.0), "not one of its 4 vertices"),
    ([dataclasses.replace(i, param1=3.5) for i in SQUARE], "whole number"),
    ([circle_item(ORIGIN, (0.0, 0.0), 0.0)], "radius 0 m"),
    ([circle_item(ORIGIN, (0.0, 0.0), -3.0)], "radius -3 m"),
    (_replace(SQUARE, 0, frame=1), "frame 1 is not supported"),
    ([FakeItem(NAV_RALLY_POINT)], "command 5100 is not a fence item"),
    ([FakeItem("five thousand")], "is not a number"),
    (polygon_items(ORIGIN, [(0.0, 0.0), (10.0, 10.0), (0.0, 10.0), (10.0, 0.0)]), "cross"),
    (polygon_items(ORIGIN, [(0.0, 0.0), (5.0, 5.0), (10.0, 10.0)]), "no area"),
])
def test_bad_fence_items_are_refused_with_the_reason(items, words):
    with pytest.raises(FenceError) as info:
        build_fence(items, ORIGIN)
    assert words in str(info.value), str(info.value)
    assert "item" in str(info.value), f"the reason names the item: {info.value}"


def test_too_many_items_are_refused_before_any_geometry():
    items = square_items(ORIGIN, 20.0) * 17          # 68 items, PX4 holds 64
    with pytest.raises(FenceError, match="68 fence items, at most 64"):
        build_fence(items, ORIGIN)
    with pytest.raises(RallyError, match="33 rally points, at most 32"):
        rally_points([rally_item(ORIGIN, 20.0, 0.0)] * 33, ORIGIN)


def test_an_empty_plan_is_an_empty_fence():
    assert build_fence((), ORIGIN).empty


def test_rally_points_in_the_local_frame_with_absolute_and_relative_altitudes():
    rally = rally_points([rally_item(ORIGIN, 30.0, 40.0, 10.0, relative=True),
                          rally_item(ORIGIN, -50.0, 0.0, 500.0, relative=False)], ORIGIN)
    rel, absolute = rally.points
    assert (rel.north_m, rel.east_m) == pytest.approx((30.0, 40.0), abs=PROJECTION_TOL_M)
    assert rel.down_m(ORIGIN.alt_m, home_down_m=-2.0) == pytest.approx(-12.0), "10 m above a home 2 m up"
    assert absolute.down_m(ORIGIN.alt_m, home_down_m=-2.0) == pytest.approx(488.0 - 500.0)


@pytest.mark.parametrize("item, words", [
    (dataclasses.replace(rally_item(ORIGIN, 10.0, 0.0), z=math.nan), "z is nan"),
    (dataclasses.replace(rally_item(ORIGIN, 10.0, 0.0), frame=2), "frame 2"),
    (FakeItem(NAV_RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, x=0, y=0), "latitude and longitude 0"),
    (FakeItem(NAV_FENCE_POLYGON_VERTEX_INCLUSION, x=lat_lon_e7(ORIGIN, 1, 1)[0], y=lat_lon_e7(ORIGIN, 1, 1)[1]),
     "not a rally point"),
])
def test_bad_rally_items_are_refused_with_the_reason(item, words):
    with pytest.raises(RallyError) as info:
        rally_points([item], ORIGIN)
    assert words in str(info.value), str(info.value)


HOME_NED = (0.0, 0.0, 0.0)


def test_return_goes_to_the_closest_rally_point_when_nearer_than_home():
    items = [rally_item(ORIGIN, 100.0, 0.0), dataclasses.replace(rally_item(ORIGIN, 60.0, 0.0), seq=1)]
    rally = rally_points(items, ORIGIN)
    dest = return_destination((70.0, 0.0, -20.0), HOME_NED, rally)
    assert dest.rally_seq == 1 and dest.ned_m[:2] == pytest.approx((60.0, 0.0), abs=PROJECTION_TOL_M), dest
    assert dest.label == "rally point 1"


def test_return_goes_home_when_home_is_nearer_or_the_rally_point_is_at_home():
    far = rally_points([rally_item(ORIGIN, 100.0, 0.0)], ORIGIN)
    assert return_destination((30.0, 0.0, -20.0), HOME_NED, far).rally_seq is None
    # PX4 MIN_DIST_THRESHOLD: a rally point must be more than 2 m nearer than home
    almost = rally_points([rally_item(ORIGIN, 41.5, 0.0)], ORIGIN)
    assert return_destination((20.0, 0.0, -20.0), HOME_NED, almost).rally_seq is None
    # PX4 MAX_DIST_FROM_HOME_FOR_LAND_APPROACHES: rally points within 10 m of home are not considered
    at_home = rally_points([rally_item(ORIGIN, 9.0, 0.0)], ORIGIN)
    assert return_destination((12.0, 0.0, -20.0), HOME_NED, at_home).label == "home"
