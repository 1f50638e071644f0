"""A mission whose path leaves the geofence, closed loop (commander + navigator + real flight core
on the simulator's physics and sensors, default noise, in process).

The inclusion fence is an L around home (truth NE, m): a north arm (north -20..60, east -20..5)
and an east arm (north -20..5, east -20..60). Both mission waypoints lie inside it, so the
mission passes PX4's feasibility check, but the straight leg from the north arm (50, -5) to the
east arm (-5, 50) cuts the notch: it leaves the fence through the north arm's east edge (east =
5 m) at about 40 m north. GF_ACTION 2 (Hold): the action must start before the vehicle is 1 m past
the fence (issue 9); how far past it acted, stopped and held is printed.
"""
from __future__ import annotations

import math
from functools import lru_cache

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_MISSION
from autopilot.estimator.local_frame import LocalOrigin
from autopilot.events import EventBus
from autopilot.mission.items import MissionItem
from autopilot.mission.plans import PlanStore
from autopilot.mission.progress import MissionProgress
from commander_flight import Flight
from sitl.geo import DEFAULT_HOME

M = mavlink
TRUTH_HOME = LocalOrigin(DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m)
L_FENCE_NE_M = ((-20.0, -20.0), (60.0, -20.0), (60.0, 5.0), (5.0, 5.0), (5.0, 60.0), (-20.0, 60.0))
EXIT_EDGE_EAST_M = 5.0             # the north arm's east edge, where the leg leaves the fence
WAYPOINTS_NE_M = ((50.0, -5.0), (-5.0, 50.0))
ALT_M = 5.0
PAST_FENCE_LIMIT_M = 1.0           # issue 9: the breach action starts before 1 m past the fence


def _item(seq: int, mission_type: int, command: int, north_m: float, east_m: float, frame: int, z: float,
          p1: float = 0.0, p2: float = 0.0) -> MissionItem:
    lat, lon, _ = TRUTH_HOME.to_geodetic((north_m, east_m, 0.0))
    return MissionItem(seq, frame, command, 0, 1, p1, p2, 0.0, math.nan, int(round(lat * 1e7)),
                       int(round(lon * 1e7)), z, mission_type)


def _past_fence_m(north_m: float, east_m: float) -> float:
    """How far outside the L the point is (m; negative inside), where the leg leaves it: past the
    north arm's east edge while north of the east arm."""
    return east_m - EXIT_EDGE_EAST_M if north_m > EXIT_EDGE_EAST_M else -math.inf


@lru_cache(maxsize=None)
def mission_through_the_notch() -> dict:
    events = EventBus()
    plans = PlanStore(None, events)
    progress = MissionProgress()
    progress.follow(plans)
    fence = [_item(k, M.MAV_MISSION_TYPE_FENCE, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, n, e,
                   M.MAV_FRAME_GLOBAL_INT, 0.0, p1=float(len(L_FENCE_NE_M))) for k, (n, e) in enumerate(L_FENCE_NE_M)]
    mission = [_item(k, M.MAV_MISSION_TYPE_MISSION, M.MAV_CMD_NAV_WAYPOINT, n, e, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                     ALT_M, p2=2.0) for k, (n, e) in enumerate(WAYPOINTS_NE_M)]
    assert plans.replace(M.MAV_MISSION_TYPE_FENCE, fence) is None
    assert plans.replace(M.MAV_MISSION_TYPE_MISSION, mission) is None
    f = Flight({"GF_ACTION": 2}, plans=plans, mission_progress=progress, events=events)
    f.take_off(ALT_M)
    result = f.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    assert result.ok, (result, f.log[-3:])
    acted_at = None
    farthest = -math.inf
    t_end = f.t_s + 60.0
    while f.t_s < t_end:
        f.step()
        n, e = (float(v) for v in f.loop.truth().pos_ned_m[:2])
        if acted_at is None and f.cmd.mode_name == "AUTO.LOITER":
            acted_at = (f.t_s, n, e)
            t_end = f.t_s + 10.0
        if acted_at is not None:
            farthest = max(farthest, _past_fence_m(n, e))
    assert acted_at is not None, f"no geofence action: mode {f.cmd.mode_name}, events {f.log[-6:]}"
    n, e = (float(v) for v in f.loop.truth().pos_ned_m[:2])
    figures = {"acted_past_m": _past_fence_m(acted_at[1], acted_at[2]), "farthest_past_m": farthest,
               "held_past_m": _past_fence_m(n, e), "reached": progress.reached_count,
               "texts": [t for _, t in f.log if "eofence" in t]}
    print(f"\nmission through the fence's notch: hold started {figures['acted_past_m']:.2f} m past the fence "
          f"(at {acted_at[1]:.1f}, {acted_at[2]:.1f} m NE), farthest {figures['farthest_past_m']:.2f} m, held "
          f"{figures['held_past_m']:.2f} m; items reached {figures['reached']}; {figures['texts']}")
    return figures


def test_the_breach_action_starts_before_1_m_past_the_fence():
    figures = mission_through_the_notch()
    assert figures["reached"] == 1, f"the first waypoint (inside) should be reached: {figures}"
    assert figures["acted_past_m"] < PAST_FENCE_LIMIT_M, figures
    assert any(t.startswith("Geofence") for t in figures["texts"]), figures


def test_the_hold_ends_back_inside_the_fence():
    figures = mission_through_the_notch()
    assert figures["held_past_m"] < 0.0, figures
