"""AUTO.MISSION in the commander (state_machine.py + mission_mode.py + mission_checks.py) on the
point-mass vehicle, with the real plan store and mission progress: PX4's feasibility refusals,
the start from the ground, pause and resume, a jump, the end of the mission, an RTL item, and a
new upload in flight."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_LOITER, SUB_AUTO_MISSION, SUB_AUTO_RTL
from autopilot.events import EventBus
from autopilot.mission.items import MissionItem
from autopilot.mission.plans import PlanStore
from autopilot.mission.progress import MissionProgress
from commander_fakes import HOME, Rig

M = mavlink
MISSION = M.MAV_MISSION_TYPE_MISSION
ALT_M = 10.0


def item(seq, command, north_m=0.0, east_m=0.0, up_m=ALT_M, p1=0.0, p2=0.0, here=False,
         frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
    lat, lon, _ = HOME.to_geodetic((north_m, east_m, 0.0))
    x, y = (0, 0) if here else (int(round(lat * 1e7)), int(round(lon * 1e7)))
    return MissionItem(seq, frame, command, 0, 1, p1, p2, 0.0, math.nan, x, y, up_m, MISSION)


def waypoints(*points, radius_m=1.0):
    return [item(k, M.MAV_CMD_NAV_WAYPOINT, n, e, p2=radius_m) for k, (n, e) in enumerate(points)]


class MissionRig(Rig):
    def __init__(self, items=(), overrides=None):
        events = EventBus()
        self.plans = PlanStore(None, events)
        self.progress = MissionProgress()
        self.progress.follow(self.plans)
        super().__init__(overrides, plans=self.plans, events=events, mission_progress=self.progress)
        if items:
            assert self.plans.replace(MISSION, items) is None
        self.step(300)       # GPS fix, home

    @property
    def mode(self):
        return self.cmd.main_mode, self.cmd.sub_mode

    def run_until(self, condition, max_s=200.0):
        for _ in range(int(max_s * 250)):
            if condition():
                return True
            self.step()
        return False

    @property
    def pos(self):
        return self.core.vehicle.pos_ned_m


def test_no_mission_is_refused_with_pxs_reason():
    rig = MissionRig()
    result = rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    assert not result.ok and "no mission" in result.reason, result
    assert rig.mode == (MAIN_AUTO, SUB_AUTO_LOITER)


@pytest.mark.parametrize("items,words", [
    ([item(0, M.MAV_CMD_NAV_WAYPOINT, 2000.5, 0.0)], "First waypoint too far away: 2000m, 900 max"),
    ([item(0, M.MAV_CMD_NAV_WAYPOINT, 10.0, 0.0), item(1, M.MAV_CMD_NAV_TAKEOFF, here=True)],
     "takeoff not first waypoint item"),
    ([item(0, M.MAV_CMD_NAV_LAND, here=True)], "starts with landing"),
    ([item(0, M.MAV_CMD_NAV_TAKEOFF, up_m=2.5, here=True)], "Takeoff altitude too low"),
])
def test_infeasible_missions_are_refused_by_name(items, words):
    rig = MissionRig(items)
    result = rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    assert not result.ok and words in result.reason, result
    assert words in " ".join(rig.recorder.texts()), rig.recorder.texts()


def test_mission_from_the_ground_takes_off_flies_the_waypoints_and_holds_at_the_end():
    rig = MissionRig(waypoints((15.0, 0.0), (15.0, 15.0)))
    assert rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION).ok
    assert rig.cmd.request_arm().ok
    assert rig.run_until(lambda: rig.progress.state == M.MISSION_STATE_COMPLETE), (rig.pos, rig.progress.state)
    assert rig.progress.reached_count == 2 and rig.progress.last_reached_seq == 1
    rig.step(500)
    assert math.hypot(rig.pos[0] - 15.0, rig.pos[1] - 15.0) < 1.0 and abs(rig.pos[2] + ALT_M) < 0.5, rig.pos
    assert rig.mode == (MAIN_AUTO, SUB_AUTO_MISSION) and rig.cmd.armed


def test_hold_pauses_and_mission_mode_resumes_at_the_current_item():
    rig = MissionRig(waypoints((40.0, 0.0), (40.0, 10.0)))
    rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    rig.cmd.request_arm()
    assert rig.run_until(lambda: rig.pos[0] > 15.0)
    assert rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_LOITER).ok
    assert rig.progress.state == M.MISSION_STATE_PAUSED
    rig.step(1000)
    paused_at = rig.pos[0]
    rig.step(500)
    assert abs(rig.pos[0] - paused_at) < 0.2, "moved while paused"
    assert paused_at < 38.0, paused_at
    assert rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION).ok
    assert rig.progress.current_seq == 0 and rig.progress.state == M.MISSION_STATE_ACTIVE
    assert rig.run_until(lambda: rig.progress.state == M.MISSION_STATE_COMPLETE)
    assert rig.progress.last_reached_seq == 1


def test_set_current_while_flying_jumps():
    rig = MissionRig(waypoints((30.0, 0.0), (30.0, 30.0), (0.0, 30.0)))
    rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    rig.cmd.request_arm()
    assert rig.run_until(lambda: -rig.pos[2] > ALT_M - 1.0)
    assert rig.progress.request_current(2)
    assert rig.run_until(lambda: rig.progress.state == M.MISSION_STATE_COMPLETE)
    assert rig.progress.reached_count == 1 and rig.progress.last_reached_seq == 2, "items 0 and 1 were skipped"


def test_rtl_item_returns_and_a_new_upload_in_flight_restarts():
    items = waypoints((10.0, 0.0)) + [item(1, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=M.MAV_FRAME_MISSION, here=True)]
    rig = MissionRig(items, overrides={"RTL_RETURN_ALT": 10.0})
    rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    rig.cmd.request_arm()
    assert rig.run_until(lambda: rig.mode == (MAIN_AUTO, SUB_AUTO_RTL)), rig.recorder.texts()
    assert rig.progress.last_reached_seq == 1

    rig2 = MissionRig(waypoints((40.0, 0.0)))
    rig2.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    rig2.cmd.request_arm()
    assert rig2.run_until(lambda: rig2.pos[0] > 10.0)
    assert rig2.plans.replace(MISSION, waypoints((0.0, -20.0))) is None
    assert rig2.run_until(lambda: rig2.progress.state == M.MISSION_STATE_COMPLETE)
    assert math.hypot(rig2.pos[0], rig2.pos[1] + 20.0) < 1.5, rig2.pos
    assert any("Mission changed" in t for t in rig2.recorder.texts()), rig2.recorder.texts()
