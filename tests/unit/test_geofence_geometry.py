"""Fence geometry in the local frame: polygons (convex, concave, holes), circles, how several
areas combine (PX4: every area must pass), ray crossings and the simple-polygon check."""
from __future__ import annotations

import math

import pytest

from autopilot.geofence.fence import Fence
from autopilot.geofence.geometry import CircleArea, PolygonArea, polygon_problem


def square(half: float, inclusion: bool = True, centre=(0.0, 0.0)) -> PolygonArea:
    cn, ce = centre
    return PolygonArea(inclusion, (cn - half, cn - half, cn + half, cn + half),
                       (ce - half, ce + half, ce + half, ce - half))


# An L: the 20 m x 20 m square with its north-east quarter cut out (concave at (0, 0)).
L_SHAPE = PolygonArea(True, (-10.0, -10.0, 0.0, 0.0, 10.0, 10.0), (-10.0, 10.0, 10.0, 0.0, 0.0, -10.0))


@pytest.mark.parametrize("point, inside", [
    ((0.0, 0.0), True), ((9.99, 9.99), True), ((-9.99, 0.0), True),
    ((10.01, 0.0), False), ((0.0, -10.01), False), ((100.0, 100.0), False),
])
def test_square_inside_and_outside(point, inside):
    assert square(10.0).contains(*point) is inside, point


@pytest.mark.parametrize("point, inside", [
    ((-5.0, -5.0), True), ((5.0, -5.0), True), ((-5.0, 5.0), True),
    ((5.0, 5.0), False),              # the cut-out quarter
    ((0.5, 0.5), False), ((-0.5, 0.5), True), ((0.5, -0.5), True),
])
def test_concave_polygon(point, inside):
    assert L_SHAPE.contains(*point) is inside, point


def test_exclusion_inside_an_inclusion_is_a_hole():
    fence = Fence((square(20.0), square(5.0, inclusion=False, centre=(10.0, 0.0))))
    assert fence.allows(0.0, 0.0)
    assert not fence.allows(10.0, 0.0), "inside the hole"
    assert fence.allows(16.0, 0.0), "between the hole and the outer edge"
    assert not fence.allows(21.0, 0.0), "outside the inclusion polygon"
    assert fence.has_inclusion


def test_circles_are_strict_at_the_radius():
    inc = CircleArea(True, 10.0, -5.0, 15.0)
    assert inc.contains(10.0, -5.0)
    assert inc.contains(10.0 + 14.999, -5.0)
    assert not inc.contains(10.0 + 15.0, -5.0), "PX4 insideCircle: dist^2 < r^2"
    exc = CircleArea(False, 0.0, 0.0, 3.0)
    assert not exc.allows(1.0, 1.0) and exc.allows(3.0, 0.1)


def test_several_inclusion_areas_must_all_pass():
    """PX4 v1.14+ geofence.cpp: every area is AND-ed, so two inclusions allow their overlap only."""
    fence = Fence((square(10.0, centre=(0.0, 0.0)), CircleArea(True, 0.0, 15.0, 10.0)))
    assert fence.allows(0.0, 8.0), "in both"
    assert not fence.allows(0.0, -5.0), "in the square only"
    assert not fence.allows(0.0, 20.0), "in the circle only"


def test_empty_fence_allows_everything():
    assert Fence().allows(1e6, -1e6) and Fence().empty


def test_ray_hits_a_square_and_a_circle_at_the_right_distances():
    hits = sorted(square(10.0).ray_hits(0.0, 0.0, 1.0, 0.0))
    assert hits == pytest.approx([10.0]), hits
    d = math.sqrt(0.5)
    corners = {round(t, 9) for t in square(10.0).ray_hits(-20.0, -20.0, d, d)}   # each corner ends two edges
    assert sorted(corners) == pytest.approx([10 * math.sqrt(2), 30 * math.sqrt(2)])
    assert sorted(CircleArea(True, 0.0, 0.0, 5.0).ray_hits(-10.0, 0.0, 1.0, 0.0)) == pytest.approx([5.0, 15.0])
    assert CircleArea(True, 0.0, 0.0, 5.0).ray_hits(-10.0, 6.0, 1.0, 0.0) == []


@pytest.mark.parametrize("north, east, why", [
    ((0.0, 10.0, 0.0, 10.0), (0.0, 10.0, 10.0, 0.0), "cross"),        # a bow tie
    ((0.0, 5.0, 10.0), (0.0, 5.0, 10.0), "no area"),                   # on one line
])
def test_polygon_problems_are_named(north, east, why):
    problem = polygon_problem(north, east)
    assert problem is not None and why in problem, problem


def test_simple_polygons_have_no_problem():
    assert polygon_problem(L_SHAPE.north_m, L_SHAPE.east_m) is None
    assert polygon_problem(square(3.0).north_m, square(3.0).east_m) is None
