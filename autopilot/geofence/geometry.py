"""Fence areas in the local frame: polygons and circles, each an inclusion or an exclusion.

Pure math on floats, north/east in metres from the estimator's origin. An area `allows` a point
when the point is inside an inclusion area or outside an exclusion area. `ray_hits` gives the
distances along a ray at which it meets the area's boundary (what the breach handling uses to
find where a path first leaves the fence).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

_EPS = 1e-12
# Below this a polygon counts as vertices on one line (degE7 rounding leaves centimetres), m^2;
# our choice
MIN_POLYGON_AREA_M2 = 1.0


@dataclass(frozen=True)
class PolygonArea:
    inclusion: bool
    north_m: tuple[float, ...]     # vertices in order, the polygon closes itself
    east_m: tuple[float, ...]

    def contains(self, north_m: float, east_m: float) -> bool:
        """Inside by the even-odd rule (PNPOLY, W. R. Franklin; PX4 geofence.cpp insidePolygon
        runs it on lat/lon: east is its x axis, north its y)."""
        ns, es = self.north_m, self.east_m
        inside = False
        j = len(ns) - 1
        for i in range(len(ns)):
            ei, ej = es[i], es[j]
            if (ei >= east_m) != (ej >= east_m):
                n_cross = (ns[j] - ns[i]) * (east_m - ei) / (ej - ei) + ns[i]
                if north_m <= n_cross:
                    inside = not inside
            j = i
        return inside

    def allows(self, north_m: float, east_m: float) -> bool:
        return self.contains(north_m, east_m) == self.inclusion

    def ray_hits(self, north_m: float, east_m: float, dir_n: float, dir_e: float) -> list[float]:
        """Distances >= 0 along the unit direction (dir_n, dir_e) where the ray meets an edge."""
        hits = []
        ns, es = self.north_m, self.east_m
        j = len(ns) - 1
        for i in range(len(ns)):
            t = _ray_segment(north_m, east_m, dir_n, dir_e, ns[j], es[j], ns[i], es[i])
            if t is not None:
                hits.append(t)
            j = i
        return hits


@dataclass(frozen=True)
class CircleArea:
    inclusion: bool
    centre_north_m: float
    centre_east_m: float
    radius_m: float

    def contains(self, north_m: float, east_m: float) -> bool:
        """Strictly inside the radius (PX4 geofence.cpp insideCircle)."""
        dn, de = north_m - self.centre_north_m, east_m - self.centre_east_m
        return dn * dn + de * de < self.radius_m * self.radius_m

    def allows(self, north_m: float, east_m: float) -> bool:
        return self.contains(north_m, east_m) == self.inclusion

    def ray_hits(self, north_m: float, east_m: float, dir_n: float, dir_e: float) -> list[float]:
        return circle_ray_hits(self.centre_north_m, self.centre_east_m, self.radius_m,
                               north_m, east_m, dir_n, dir_e)


def circle_ray_hits(centre_n: float, centre_e: float, radius_m: float, north_m: float, east_m: float,
                    dir_n: float, dir_e: float) -> list[float]:
    """Distances >= 0 along a unit direction where the ray meets a circle."""
    fn, fe = north_m - centre_n, east_m - centre_e
    b = fn * dir_n + fe * dir_e
    c = fn * fn + fe * fe - radius_m * radius_m
    disc = b * b - c
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    return [t for t in (-b - root, -b + root) if t >= 0.0]


def _ray_segment(pn, pe, dn, de, an, ae, bn, be) -> float | None:
    """Distance along the ray p + t d (t >= 0) to the segment a-b, or None when they miss."""
    sn, se = bn - an, be - ae
    denom = dn * se - de * sn
    if abs(denom) < _EPS:
        return None                      # parallel (a collinear overlap needs no crossing)
    qn, qe = an - pn, ae - pe
    t = (qn * se - qe * sn) / denom
    s = (qn * de - qe * dn) / denom
    if t < 0.0 or s < 0.0 or s > 1.0:
        return None
    return t


def polygon_problem(north_m: tuple[float, ...], east_m: tuple[float, ...]) -> str | None:
    """Why a vertex list is not a simple polygon (None when it is): no area, or two edges
    crossing (PX4 geofence.cpp: "Only supports non-complex polygons (not self intersecting)")."""
    n = len(north_m)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue                   # neighbouring edges share a vertex
            if _segments_cross(north_m[i], east_m[i], north_m[(i + 1) % n], east_m[(i + 1) % n],
                               north_m[j], east_m[j], north_m[(j + 1) % n], east_m[(j + 1) % n]):
                return f"edges {i}-{(i + 1) % n} and {j}-{(j + 1) % n} cross (a simple polygon is needed)"
    area_m2 = 0.5 * abs(sum(north_m[i] * east_m[(i + 1) % n] - north_m[(i + 1) % n] * east_m[i] for i in range(n)))
    if area_m2 < MIN_POLYGON_AREA_M2:
        return f"its vertices enclose no area ({area_m2:.3g} m^2)"
    return None


def _segments_cross(an, ae, bn, be, cn, ce, dn, de) -> bool:
    def side(pn, pe, qn, qe, rn, re) -> float:
        return (qn - pn) * (re - pe) - (qe - pe) * (rn - pn)
    d1, d2 = side(cn, ce, dn, de, an, ae), side(cn, ce, dn, de, bn, be)
    d3, d4 = side(an, ae, bn, be, cn, ce), side(an, ae, bn, be, dn, de)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0     # a proper crossing (touching is not one)
