"""The mission task's walk through the items (autopilot/navigator/mission.py), on a kinematic
vehicle that is always where the last setpoint put it: which item is current, which are reported
reached, jumps, waits, speed changes, the implicit takeoff, the requests to the commander."""
from __future__ import annotations

import math
from collections import namedtuple

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.params import CommanderConfig
from autopilot.estimator.local_frame import LocalOrigin
from autopilot.navigator.navigator import Navigator

M = mavlink
Item = namedtuple("Item", "seq frame command current autocontinue param1 param2 param3 param4 x y z mission_type")
ORIGIN = LocalOrigin(47.397742, 8.545594, 488.0)
HOME_NED = (0.0, 0.0, 0.0)
DT_US = 20_000          # the commander's 50 Hz step
M_PER_DEG_LAT = 111_194.9   # spherical earth, PX4's projection near the origin (close enough for 20 m)


def wp(seq, north_m, east_m, up_m, command=M.MAV_CMD_NAV_WAYPOINT, p1=0.0, p2=0.0, p4=math.nan,
       frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
    lat = ORIGIN.lat_deg + north_m / M_PER_DEG_LAT
    lon = ORIGIN.lon_deg + east_m / (M_PER_DEG_LAT * math.cos(math.radians(ORIGIN.lat_deg)))
    return Item(seq, frame, command, 0, 1, p1, p2, 0.0, p4, int(round(lat * 1e7)), int(round(lon * 1e7)), up_m, 0)


def do(seq, command, p1=0.0, p2=0.0):
    return Item(seq, M.MAV_FRAME_MISSION, command, 0, 1, p1, p2, 0.0, 0.0, 0, 0, 0.0, 0)


class Progress:
    """The MissionProgress contract, recorded."""

    def __init__(self):
        self.current_seq, self.state, self.reached, self.states = 0, M.MISSION_STATE_NOT_STARTED, [], []

    def advance_to(self, seq):
        self.current_seq = seq

    def note_reached(self, seq):
        self.reached.append(seq)

    def set_state(self, state):
        self.state = state
        self.states.append(state)


class Kinematic:
    """A vehicle that moves toward the position setpoint at the setpoint's speed (or jumps to it)."""

    def __init__(self, nav, pos=(0.0, 0.0, 0.0)):
        self.nav, self.pos, self.t_us, self.landed = nav, list(pos), 0, pos[2] >= 0.0

    def step(self, n=1):
        for _ in range(n):
            self.t_us += DT_US
            sp = self.nav.update(self.t_us, True, self.pos, (0.0, 0.0, 0.0), 0.0, HOME_NED, self.landed, False, False)
            if sp.idle:
                continue
            for i in range(3):
                target = sp.pos_ned_m[i]
                if math.isfinite(target):
                    self.pos[i] += max(-0.2, min(0.2, target - self.pos[i]))   # 10 m/s at 50 Hz
                elif math.isfinite(sp.vel_ned_m_s[i]):
                    self.pos[i] += sp.vel_ned_m_s[i] * DT_US * 1e-6
            self.landed = self.pos[2] >= 0.0 and self.nav.is_landing
            if self.pos[2] > 0.0:
                self.pos[2] = 0.0


def start(items, pos=(0.0, 0.0, -10.0), landed=False, config=None):
    nav = Navigator(config)
    progress = Progress()
    vehicle = Kinematic(nav, pos)
    vehicle.landed = landed
    nav.start_mission(items, progress, ORIGIN, vehicle.pos, (0.0, 0.0, 0.0), 0.0, HOME_NED, landed, True)
    return nav, progress, vehicle


def test_waypoints_are_reached_in_order_and_the_mission_completes_holding_the_last():
    items = [wp(0, 20, 0, 10), wp(1, 20, 20, 10), wp(2, 0, 20, 10)]
    nav, progress, vehicle = start(items)
    vehicle.step(2000)
    assert progress.reached == [0, 1, 2], progress.reached
    assert progress.state == M.MISSION_STATE_COMPLETE and nav.mission.finished
    assert math.hypot(vehicle.pos[0] - 0.0, vehicle.pos[1] - 20.0) < 2.5, vehicle.pos
    assert abs(vehicle.pos[2] + 10.0) < 0.5, vehicle.pos


def test_hold_time_keeps_the_vehicle_at_the_waypoint():
    items = [wp(0, 10, 0, 10, p1=3.0), wp(1, 20, 0, 10)]
    nav, progress, vehicle = start(items)
    t_reached = None
    for _ in range(2000):
        vehicle.step()
        if progress.reached and t_reached is None:
            t_reached = vehicle.t_us
        if progress.current_seq == 1:
            break
    waited_s = (vehicle.t_us - t_reached) * 1e-6
    assert 2.9 <= waited_s <= 3.1, waited_s


def test_do_jump_repeats_its_target_the_given_number_of_times():
    items = [wp(0, 10, 0, 10), wp(1, 0, 0, 10), do(2, M.MAV_CMD_DO_JUMP, p1=0, p2=2), wp(3, 0, 10, 10)]
    nav, progress, vehicle = start(items)
    vehicle.step(4000)
    assert progress.reached == [0, 1, 0, 1, 0, 1, 3], progress.reached


def test_a_jump_loop_without_a_position_item_stops_with_a_hold_request():
    items = [do(0, M.MAV_CMD_DO_JUMP, p1=0, p2=-1)]
    nav, progress, vehicle = start(items)
    assert nav.mission.requests and nav.mission.requests[0][0] == "hold", nav.mission.requests
    assert progress.state == M.MISSION_STATE_COMPLETE


def test_change_speed_sets_the_cruise_speed_and_rtl_item_asks_the_commander():
    items = [do(0, M.MAV_CMD_DO_CHANGE_SPEED, p1=1, p2=2.5), wp(1, 10, 0, 10), do(2, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)]
    nav, progress, vehicle = start(items)
    assert ("speed", 2.5) in nav.mission.requests, nav.mission.requests   # for the commander: the cruise speed
    vehicle.step(2000)
    assert ("rtl",) in nav.mission.requests, nav.mission.requests
    assert progress.reached == [1, 2], progress.reached


def test_on_the_ground_the_mission_climbs_first_to_the_takeoff_altitude():
    config = CommanderConfig.defaults()
    items = [wp(0, 10, 0, 10)]
    nav, progress, vehicle = start(items, pos=(0.0, 0.0, 0.0), landed=True, config=config)
    assert nav.phase == "mission_takeoff"
    for _ in range(3000):
        vehicle.step()
        if nav.phase != "mission_takeoff":
            break
    assert vehicle.pos[2] <= -(config.mis_takeoff_alt - config.nav_mc_alt_rad), vehicle.pos
    assert abs(vehicle.pos[0]) < 0.1, "climbed straight up"
    vehicle.step(2000)
    assert progress.reached == [0], progress.reached


def test_land_item_flies_to_its_point_then_lands_and_completes():
    items = [wp(0, 10, 0, 10), wp(1, 10, 10, 10, command=M.MAV_CMD_NAV_LAND)]
    nav, progress, vehicle = start(items)
    for _ in range(10000):
        vehicle.step()
        if progress.state == M.MISSION_STATE_COMPLETE:
            break
    assert progress.reached == [0, 1], progress.reached
    assert math.hypot(vehicle.pos[0] - 10.0, vehicle.pos[1] - 10.0) < 0.5 and vehicle.pos[2] == 0.0, vehicle.pos


@pytest.mark.parametrize("frame,z,expected_down", [
    (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 12.0, -12.0),
    (M.MAV_FRAME_GLOBAL_INT, 488.0 + 7.0, -7.0),
])
def test_altitude_frames(frame, z, expected_down):
    nav, progress, vehicle = start([wp(0, 0, 5, z, frame=frame)])
    vehicle.step(1500)
    assert abs(vehicle.pos[2] - expected_down) < 0.5, (vehicle.pos, expected_down)


def test_the_nose_turns_toward_the_next_waypoint_at_mpc_yawrauto_max_with_its_rate_as_feed_forward():
    items = [wp(0, 20, 0, 10, p2=2.0), wp(1, 20, 20, 10, p2=2.0)]      # north, then east: 90 deg at the corner
    nav, progress, vehicle = start(items)
    yaw_deg, yawspeed_deg_s = [], []
    update = nav.update

    def recording_update(*args):
        sp = update(*args)
        yaw_deg.append(math.degrees(sp.yaw_rad))
        yawspeed_deg_s.append(math.degrees(sp.yawspeed_rad_s))
        return sp

    nav.update = recording_update
    vehicle.step(1500)
    assert progress.reached == [0, 1], progress.reached
    steps_deg = [b - a for a, b in zip(yaw_deg, yaw_deg[1:])]
    assert yaw_deg[0] == pytest.approx(0.0) and yaw_deg[-1] == pytest.approx(90.0, abs=0.01), (yaw_deg[0], yaw_deg[-1])
    assert max(steps_deg) <= 60.0 * DT_US * 1e-6 + 1e-9, max(steps_deg)       # PX4 MPC_YAWRAUTO_MAX 60 deg/s
    assert max(yawspeed_deg_s) == pytest.approx(60.0, abs=1.0), max(yawspeed_deg_s)
