"""Mission feasibility, checked when AUTO.MISSION is asked for (and at arming in it), as PX4's
navigator FeasibilityChecker does for a multicopter; the first failure is the refusal's reason,
in PX4's words (src/modules/navigator/MissionFeasibility/FeasibilityChecker.cpp).

- the first item with a position lies within MIS_DIST_1WP of home (0 or less: no limit);
- a takeoff item comes before every item with a position, and climbs at least 1 m above its
  acceptance radius;
- landed, the mission does not start with a landing;
- items with altitudes above home need a home position;
- MIS_TKO_LAND_REQ: whether a takeoff and / or a landing item is required;
- every position item lies inside the geofence (`inside_fence(lat, lon, alt_amsl) -> bool`, when given).
"""
from __future__ import annotations

import math
from typing import Callable

from autopilot.mission.items import DEG_E7_PER_DEG
from autopilot.navigator import mission_targets as mt
from contract.map_projection import project

# MIS_TKO_LAND_REQ values (PX4 mission_params.c)
TKO_LAND_NOT_REQUIRED, TKO_REQUIRED, LAND_REQUIRED, TKO_AND_LAND_REQUIRED, TKO_LAND_BOTH_OR_NEITHER = 0, 1, 2, 3, 4


def mission_refusal(items, home, landed: bool, cfg, inside_fence: Callable | None = None) -> str | None:
    """None when the mission may fly, else PX4's rejection text. home: commander Home or None."""
    if not items:
        return "Mission rejected: no mission uploaded"
    home_alt = home.alt_m if home is not None else math.nan
    found_position = has_takeoff = has_land = first_checked = False
    for index, item in enumerate(items):
        number = index + 1
        cmd = item.command
        if index == 0 and cmd == mt.NAV_LAND and landed:
            return "Mission rejected: starts with landing"
        if item.frame in mt.FRAMES_ABOVE_HOME and home is None and mt.flies_to_position(item):
            return f"Mission rejected: No home pos, WP {number} uses rel alt"
        if cmd == mt.NAV_TAKEOFF:
            refusal = _takeoff_refusal(item, home_alt, cfg, found_position)
            if refusal is not None:
                return refusal
            has_takeoff = True
        has_land |= cmd == mt.NAV_LAND
        if not mt.flies_to_position(item):
            continue
        found_position = True
        if not first_checked and home is not None and not mt.means_here(item):
            first_checked = True
            refusal = _first_waypoint_refusal(item, home, cfg.mis_dist_1wp)
            if refusal is not None:
                return refusal
        if inside_fence is not None and not mt.means_here(item):
            alt = mt.altitude_amsl_m(item, home_alt)
            if not inside_fence(item.x / DEG_E7_PER_DEG, item.y / DEG_E7_PER_DEG, alt):
                return f"Geofence violation for waypoint {number}"
    return _takeoff_land_refusal(int(cfg.mis_tko_land_req), has_takeoff, has_land)


def _takeoff_refusal(item, home_alt_m: float, cfg, found_position: bool) -> str | None:
    if found_position:
        return "Mission rejected: takeoff not first waypoint item"
    alt_amsl = mt.altitude_amsl_m(item, home_alt_m)
    # PX4: the takeoff must climb 1 m beyond the acceptance radius (a takeoff item's is NAV_ACC_RAD),
    # so that it is not reached before the vehicle is a metre up
    if math.isfinite(alt_amsl) and math.isfinite(home_alt_m) and alt_amsl - home_alt_m - 1.0 < cfg.nav_acc_rad:
        return "Mission rejected: Takeoff altitude too low!"
    return None


def _first_waypoint_refusal(item, home, max_dist_m: float) -> str | None:
    if max_dist_m <= 0.0:
        return None
    north, east = project(home.lat_deg, home.lon_deg, item.x / DEG_E7_PER_DEG, item.y / DEG_E7_PER_DEG)
    dist_m = math.hypot(north, east)
    if dist_m < max_dist_m:
        return None
    return f"First waypoint too far away: {int(dist_m)}m, {int(max_dist_m)} max"


def _takeoff_land_refusal(requirement: int, has_takeoff: bool, has_land: bool) -> str | None:
    if requirement == TKO_REQUIRED and not has_takeoff:
        return "Mission rejected: Takeoff waypoint required."
    if requirement == LAND_REQUIRED and not has_land:
        return "Mission rejected: Landing waypoint/pattern required."
    if requirement == TKO_AND_LAND_REQUIRED and not (has_takeoff and has_land):
        return "Mission rejected: Takeoff or Landing item missing."
    if requirement == TKO_LAND_BOTH_OR_NEITHER and has_takeoff != has_land:
        return ("Mission rejected: Add Landing item or remove Takeoff." if has_takeoff
                else "Mission rejected: Add Takeoff item or remove Landing.")
    return None
