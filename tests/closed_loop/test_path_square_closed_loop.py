"""A 20 m square at 5 m/s flown as a real mission, closed loop (commander + mission executor +
real flight core on the simulator's physics and sensors, default noise, in process), for each
multirotor airframe.

Flight: converge -> arm -> take off to 10 m above home (the commander) -> 2 s of hold -> the
square as four NAV_WAYPOINT items (GLOBAL_RELATIVE_ALT_INT, 10 m above home, 2 m acceptance
radius, no hold time, yaw NaN: the nose toward each waypoint, PX4's default MPC_YAW_MODE 0) from
the hold point P0 to P0 + (20, 0), (20, 20), (0, 20) and back to P0 (north, east in m, laid out in
the estimator's frame and converted with its origin), stored in a PlanStore with its
MissionProgress, flown in AUTO.MISSION (autopilot/navigator/mission.py on the PathSmoother)
started from the hold, until MISSION_STATE_COMPLETE and SETTLE_S more. A waypoint is "reported
reached" when MissionProgress.reached_count goes up (what MISSION_ITEM_REACHED reports).

Figures on ground truth, per airframe (definitions in fleet/path_metrics.py): the planned
polyline is mapped onto the truth by the offset truth - estimate when the square starts (the
simulated GPS's offset then, which no estimator can see, is not a path-following error; how it
and the estimate's own error change during the ~30 s flight are, and stay in the figures: the
report gives that navigation error too); cross-track RMS and max until the last waypoint is
reported reached, outside the acceptance circles of the three corners; the overshoot at each
corner and past the final waypoint (until the end of the settling time); the time from the mode
request until the last waypoint is reported reached against the jerk-limited expected time
(MPC_ACC_HOR, MPC_JERK_AUTO, the corner speed as the smoother plans it). The bounds are
fleet/path_metrics.py MISSION_BOUNDS (issue 9's figures).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.params import CommanderConfig
from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_MISSION
from autopilot.events import EventBus
from autopilot.mission.items import MissionItem
from autopilot.mission.plans import PlanStore
from autopilot.mission.progress import MissionProgress
from commander_flight import Flight
from fleet.path_metrics import MISSION_BOUNDS, PathMetrics, SpeedProfile, path_metrics
from sitl.sensors import STANDALONE_GPS, SensorParams

M = mavlink
AIRFRAMES = ("quad_x", "hex_x", "tri", "tcopter")
SIDE_M = 20.0
HEIGHT_M = 10.0
SPEED_M_S = 5.0
ACCEPTANCE_RADIUS_M = 2.0
CORNERS_NE_M = ((SIDE_M, 0.0), (SIDE_M, SIDE_M), (0.0, SIDE_M), (0.0, 0.0))   # from P0
SETTLE_S = 3.0                    # flown on after the mission is complete (the stop)
SQUARE_TIMEOUT_S = 60.0
BOUNDS = MISSION_BOUNDS


@dataclass(frozen=True)
class SquareFigures:
    airframe: str
    reached: int                     # waypoints reported reached, of 4
    mission_state: int               # MissionProgress.state at the end (MISSION_STATE_*)
    path: PathMetrics                # on ground truth
    max_speed_m_s: float             # truth, horizontal
    max_tilt_deg: float
    nav_error_max_m: float           # horizontal |truth - estimate - its value at the start| over the square
    cross_track_rms_estimate_m: float   # the same RMS on the estimate (what the controllers achieve on their input)

    def report(self) -> str:
        p = self.path
        corners = ", ".join(f"{x:.2f}" for x in p.corner_overshoot_m)
        return (f"{self.airframe}: {self.reached}/4 waypoints reached, mission state {self.mission_state}; "
                f"cross-track RMS {p.cross_track_rms_m:.3f} m, max {p.cross_track_max_m:.3f} m; overshoot at the "
                f"corners {corners} m, past the last waypoint {p.stop_overshoot_m:.2f} m; time {p.flown_s:.2f} s "
                f"against {p.expected_s:.2f} s expected ({100.0 * (p.time_ratio - 1.0):+.1f} %); max speed "
                f"{self.max_speed_m_s:.2f} m/s, max tilt {self.max_tilt_deg:.1f} deg; navigation error up to {self.nav_error_max_m:.2f} m; "
                f"cross-track RMS of the estimate {self.cross_track_rms_estimate_m:.3f} m")


def _take_off(airframe: str, sensor_params=None) -> tuple[Flight, PlanStore, MissionProgress]:
    events = EventBus()
    plans = PlanStore(None, events)
    progress = MissionProgress()
    progress.follow(plans)
    f = Flight(airframe_name=airframe, plans=plans, mission_progress=progress, events=events,
               sensor_params=sensor_params)
    f.take_off(HEIGHT_M, max_s=30.0)
    f.run(2.0)
    return f, plans, progress


def square_items(origin, p0_ned_m) -> list[MissionItem]:
    """The four corners as NAV_WAYPOINT items: lat/lon degE7 from the estimator's origin, 10 m
    above home, param2 the acceptance radius, param4 NaN (heading along the path)."""
    items = []
    for seq, (north_m, east_m) in enumerate(CORNERS_NE_M):
        lat_deg, lon_deg, _ = origin.to_geodetic(p0_ned_m + np.array([north_m, east_m, 0.0]))
        items.append(MissionItem(seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 1,
                                 0.0, ACCEPTANCE_RADIUS_M, 0.0, math.nan,
                                 int(round(lat_deg * 1e7)), int(round(lon_deg * 1e7)), HEIGHT_M,
                                 M.MAV_MISSION_TYPE_MISSION))
    return items


def _fly_square(f: Flight, progress: MissionProgress) -> tuple[int, list[float]]:
    """AUTO.MISSION from the hold until the mission is complete, then SETTLE_S; returns the log
    index of the start and the sim time (s) at which each waypoint was reported reached."""
    i_start = len(f.loop.log.t_s)
    t_start = f.t_s
    result = f.cmd.request_mode(MAIN_AUTO, SUB_AUTO_MISSION)
    assert result.ok, (result, f.log[-4:])
    reached_t_s: list[float] = []
    count_before = progress.reached_count
    settle_until = math.inf
    while f.t_s < settle_until:
        if f.t_s - t_start > SQUARE_TIMEOUT_S:
            raise AssertionError(f"square not flown within {SQUARE_TIMEOUT_S} s: reached at {reached_t_s}, "
                                 f"item {progress.current_seq}, mission state {progress.state}, mode "
                                 f"{f.cmd.mode_name}, events {f.log[-4:]}")
        t_s = f.t_s                          # the commander's time in this step
        f.step()
        reached_t_s += [t_s] * (progress.reached_count - count_before - len(reached_t_s))
        if progress.state == M.MISSION_STATE_COMPLETE and settle_until == math.inf:
            settle_until = f.t_s + SETTLE_S
    return i_start, reached_t_s


def _fly(airframe: str, sensor_params=None) -> SquareFigures:
    f, plans, progress = _take_off(airframe, sensor_params)
    cfg = CommanderConfig.from_params(f.params)
    state = f.loop.core.state
    p0 = state.pos_ned_m.copy()
    p0[2] = f.cmd.home.pos_ned_m[2] - HEIGHT_M
    items = square_items(state.origin, p0)
    problem = plans.replace(M.MAV_MISSION_TYPE_MISSION, items)
    assert problem is None, problem
    plan_ne = [p0[:2]] + [state.origin.to_local(i.lat_deg, i.lon_deg, state.origin.alt_m)[:2] for i in items]
    start_offset = f.loop.truth().pos_ned_m[:2] - state.pos_ned_m[:2]     # truth - estimate
    i_start, reached_t_s = _fly_square(f, progress)
    assert len(reached_t_s) == len(items), (f"{len(reached_t_s)} of {len(items)} waypoints reported reached "
                                            f"at {reached_t_s}; events {f.log[-4:]}")
    t, pos, vel, est, tilt, _ = (a[i_start:] for a in f.loop.log.arrays())
    profile = SpeedProfile.from_config(cfg, SPEED_M_S)
    path = path_metrics(t, pos, [p + start_offset for p in plan_ne], ACCEPTANCE_RADIUS_M, profile,
                        reached_s=reached_t_s, vel_ned_m_s=vel)
    on_estimate = path_metrics(t, est, plan_ne, ACCEPTANCE_RADIUS_M, profile, reached_s=reached_t_s)
    in_square = slice(0, int(np.searchsorted(t, reached_t_s[-1])) + 1)
    nav = pos[in_square, :2] - est[in_square, :2] - start_offset
    return SquareFigures(
        airframe=airframe, reached=len(reached_t_s), mission_state=progress.state, path=path,
        max_speed_m_s=float(np.max(np.hypot(*vel[:, :2].T))), max_tilt_deg=float(np.max(tilt)),
        nav_error_max_m=float(np.max(np.hypot(*nav.T))),
        cross_track_rms_estimate_m=on_estimate.cross_track_rms_m)


@lru_cache(maxsize=None)
def flown(airframe: str) -> SquareFigures:
    figures = _fly(airframe)
    print(f"\n{figures.report()}")
    return figures


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_square_mission_reaches_every_waypoint_and_completes(airframe):
    f = flown(airframe)
    assert f.reached == 4 and f.mission_state == M.MISSION_STATE_COMPLETE, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_square_flown_in_about_the_planned_time(airframe):
    f = flown(airframe)
    assert abs(f.path.time_ratio - 1.0) <= BOUNDS.time_tolerance, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_square_cross_track_rms(airframe):
    f = flown(airframe)
    assert f.path.cross_track_rms_m <= BOUNDS.cross_track_rms_m, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_square_cross_track_max(airframe):
    f = flown(airframe)
    assert f.path.cross_track_max_m <= BOUNDS.cross_track_max_m, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_square_turns_inside_the_acceptance_circles(airframe):
    f = flown(airframe)
    assert f.path.overshoot_max_m <= BOUNDS.overshoot_m, f.report()


# The standalone receiver (sitl --gps-profile standalone: 0.2 m white plus a 0.3 m, 60 s wander per
# axis) moves the fix by about 0.2-0.3 m during the ~26 s square (seed 1: the navigation error
# reaches 0.62 m), which no estimator can see: the truth's cross-track RMS then is 0.32-0.35 m. What
# the flight stack controls, the estimate's distance from the path, stays within the figure, and the
# truth stays within the 1 m bound anywhere.
@lru_cache(maxsize=None)
def flown_on_the_standalone_receiver() -> SquareFigures:
    figures = _fly("quad_x", SensorParams(gps=STANDALONE_GPS))
    print(f"\nstandalone GPS: {figures.report()}")
    return figures


def test_square_on_the_standalone_receiver_keeps_the_estimate_on_the_path():
    f = flown_on_the_standalone_receiver()
    assert f.reached == 4, f.report()
    assert f.cross_track_rms_estimate_m <= BOUNDS.cross_track_rms_m, f.report()
    assert f.path.cross_track_max_m <= BOUNDS.cross_track_max_m, f.report()
