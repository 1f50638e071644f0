"""Is the vehicle (or where it would stop) outside the fence, and where does a breach hold stop?

    breach = check_breach(fence, cfg, home_ned_m, pos_ned_m, vel_ned_m_s, predict=True)
    breach.any, breach.reason                      # PX4's words for the first violation
    hold_ned_m = breach_hold_point(breach, fence, cfg, home_ned_m, pos_ned_m)

As PX4's navigator (src/modules/navigator/navigator_main.cpp geofence_breach_check): the test
point is the current position, or with the prediction the point the braking distance ahead
along the horizontal velocity and the vertical braking distance above or below. Three checks:
the fence areas, the horizontal distance from home (< GF_MAX_HOR_DIST passes) and the height
above home (< GF_MAX_VER_DIST passes); a limit of 0 is off, and the home limits need a home.
Local NED, m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.geofence.braking import horizontal_braking_distance_m, vertical_braking_distance_m
from autopilot.geofence.fence import Fence
from autopilot.geofence.params import GeofenceConfig

# PX4's words for each violation (src/modules/commander/HealthAndArmingChecks/checks/geofenceCheck.cpp)
FENCE_TEXT = "Geofence: approaching or outside geofence"
MAX_DISTANCE_TEXT = "Geofence: exceeding maximum distance to Home"
MAX_ALTITUDE_TEXT = "Geofence: exceeding maximum altitude above Home"
# PX4 GeofenceBreachAvoidance::generateLoiterPointForMultirotor: below this speed a hold that is
# not a fence violation stays where the vehicle is, m/s
HOLD_AHEAD_MIN_SPEED_M_S = 0.5


@dataclass(frozen=True)
class Breach:
    fence: bool                    # the test point is outside an inclusion / inside an exclusion area
    max_distance: bool             # beyond GF_MAX_HOR_DIST from home
    max_altitude: bool             # above GF_MAX_VER_DIST over home
    test_ned_m: tuple[float, float, float]
    bearing_rad: float             # of the horizontal velocity (atan2(v_east, v_north), as PX4)
    braking_m: float               # horizontal braking distance at the current speed
    vertical_braking_m: float      # signed, up positive
    speed_m_s: float               # horizontal

    @property
    def any(self) -> bool:
        return self.fence or self.max_distance or self.max_altitude

    @property
    def reason(self) -> str:
        """The first violation, in PX4's order (fence, altitude, distance; navigator_main.cpp v1.13)."""
        if self.fence:
            return FENCE_TEXT
        if self.max_altitude:
            return MAX_ALTITUDE_TEXT
        return MAX_DISTANCE_TEXT if self.max_distance else ""


def check_breach(fence: Fence, cfg: GeofenceConfig, home_ned_m, pos_ned_m, vel_ned_m_s, predict: bool) -> Breach:
    vn, ve, vd = (float(v) if math.isfinite(v) else 0.0 for v in vel_ned_m_s)
    speed = math.hypot(vn, ve)
    bearing = math.atan2(ve, vn)
    braking = horizontal_braking_distance_m(speed, cfg.braking)
    vertical = vertical_braking_distance_m(-vd, cfg.braking)
    n, e, d = float(pos_ned_m[0]), float(pos_ned_m[1]), float(pos_ned_m[2])
    if predict:
        n, e, d = n + braking * math.cos(bearing), e + braking * math.sin(bearing), d - vertical
    return Breach(fence=not fence.allows(n, e), max_distance=beyond_max_distance(cfg, home_ned_m, n, e),
                  max_altitude=above_max_altitude(cfg, home_ned_m, d), test_ned_m=(n, e, d),
                  bearing_rad=bearing, braking_m=braking, vertical_braking_m=vertical, speed_m_s=speed)


def beyond_max_distance(cfg: GeofenceConfig, home_ned_m, north_m: float, east_m: float) -> bool:
    if cfg.max_hor_dist_m <= 0.0 or home_ned_m is None:
        return False
    return not math.hypot(north_m - home_ned_m[0], east_m - home_ned_m[1]) < cfg.max_hor_dist_m


def above_max_altitude(cfg: GeofenceConfig, home_ned_m, down_m: float) -> bool:
    if cfg.max_ver_dist_m <= 0.0 or home_ned_m is None:
        return False
    return not home_ned_m[2] - down_m < cfg.max_ver_dist_m


def breach_hold_point(breach: Breach, fence: Fence, cfg: GeofenceConfig, home_ned_m,
                      pos_ned_m) -> tuple[float, float, float]:
    """Where a Hold after this breach stops: inside the fence by PX4's minimum fence distance
    (PX4 GeofenceBreachAvoidance::generateLoiterPointForMultirotor and
    generateLoiterAltitudeForMulticopter). A fence violation holds short of where the path along
    the velocity first leaves the fence (found exactly here; PX4 searches for it by bisection);
    beyond the maximum distance it holds on the line from home, that distance less the minimum
    one out; otherwise at the braking point ahead (still: where it is). Above the ceiling it holds
    the minimum vertical distance below where it would stop, at most the ceiling."""
    n, e, d = float(pos_ned_m[0]), float(pos_ned_m[1]), float(pos_ned_m[2])
    un, ue = math.cos(breach.bearing_rad), math.sin(breach.bearing_rad)
    keep_m = cfg.min_hor_fence_dist_m
    ahead_m = breach.braking_m if breach.speed_m_s > HOLD_AHEAD_MIN_SPEED_M_S else 0.0
    exit_m = first_exit_distance(fence, n, e, un, ue, breach.braking_m) if breach.fence else None
    if exit_m is not None:
        ahead_m = min(breach.braking_m, exit_m - keep_m)
    elif breach.max_distance and home_ned_m is not None:
        return (*_toward(home_ned_m, breach.test_ned_m, max(cfg.max_hor_dist_m - keep_m, 0.0)), _hold_down(breach, cfg, home_ned_m, d))
    return n + ahead_m * un, e + ahead_m * ue, _hold_down(breach, cfg, home_ned_m, d)


def first_exit_distance(fence: Fence, north_m: float, east_m: float, dir_n: float, dir_e: float,
                        max_m: float) -> float | None:
    """The distance along a unit direction at which the path first stops being allowed (0 when it
    is not allowed where it starts), or None within max_m."""
    cuts = sorted({0.0, *(t for t in fence.ray_hits(north_m, east_m, dir_n, dir_e) if t < max_m), max_m})
    if not fence.allows(north_m, east_m):
        return 0.0
    for start, end in zip(cuts, cuts[1:]):
        mid = 0.5 * (start + end)
        if not fence.allows(north_m + mid * dir_n, east_m + mid * dir_e):
            return start
    end_n, end_e = north_m + max_m * dir_n, east_m + max_m * dir_e
    return max_m if not fence.allows(end_n, end_e) else None


def _toward(home_ned_m, point_ned_m, distance_m: float) -> tuple[float, float]:
    dn, de = point_ned_m[0] - home_ned_m[0], point_ned_m[1] - home_ned_m[1]
    length = math.hypot(dn, de)
    if length < 1e-9:
        return float(home_ned_m[0]), float(home_ned_m[1])
    return home_ned_m[0] + dn / length * distance_m, home_ned_m[1] + de / length * distance_m


def _hold_down(breach: Breach, cfg: GeofenceConfig, home_ned_m, down_m: float) -> float:
    """Above the ceiling: the vertical stopping point, at most the ceiling, less PX4's minimum
    vertical fence distance (PX4 adds the braking distance without the cap, which a breach found
    at the ceiling itself, without the prediction, would put above it)."""
    if not breach.max_altitude or home_ned_m is None:
        return down_m
    to_ceiling_m = cfg.max_ver_dist_m - (home_ned_m[2] - down_m)
    return down_m - (min(breach.vertical_braking_m, to_ceiling_m) - cfg.min_ver_fence_dist_m)
