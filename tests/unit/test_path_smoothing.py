"""Smooth paths (autopilot/navigator/path_smoothing.py, jerk_limited.py, path_speed.py) flown
open loop, the vehicle on the path: PX4's limits (MPC_XY_CRUISE, MPC_ACC_HOR, MPC_JERK_AUTO,
MPC_Z_V_AUTO_UP/_DN, MPC_ACC_UP_MAX/_DOWN_MAX) hold, the path stops on its target, turns a
corner at the speed of the circle through the acceptance radius, waits for a vehicle that falls
behind, and refuses bad input without changing its state."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.jerk_limited import JerkLimitedAxis, synchronize
from autopilot.navigator.path_smoothing import PathLimits, PathSmoother
from autopilot.navigator.path_speed import max_speed_from_distance, max_speed_in_turn

DT_S = 0.02                     # the navigator's 50 Hz
CFG = CommanderConfig.defaults()
LIMITS = PathLimits.from_config(CFG)
START = (0.0, 0.0, -10.0)


def fly(smoother, target, after=None, previous=START, speed=5.0, radius=2.0, seconds=20.0, vehicle=None,
        until=None):
    """Update the smoother for `seconds` (or until until(setpoint)), the vehicle on the path unless
    given; rows of t, pos (3), vel (3), acc (3)."""
    rows = []
    for k in range(int(round(seconds / DT_S))):
        here = smoother.setpoint.pos_ned_m if vehicle is None else vehicle
        sp = smoother.update(DT_S, here, previous, target, after, speed, radius)
        rows.append([(k + 1) * DT_S, *sp.pos_ned_m, *sp.vel_ned_m_s, *sp.acc_ned_m_s2])
        if until is not None and until(sp):
            break
    return np.array(rows)


def started(at=START) -> PathSmoother:
    s = PathSmoother(LIMITS)
    s.reset(at, (0.0, 0.0, 0.0))
    return s


def test_defaults_are_px4s():
    assert (LIMITS.acc_xy_m_s2, LIMITS.jerk_m_s3, LIMITS.turn_acc_gain) == (3.0, 4.0, 0.5), LIMITS
    assert (LIMITS.acc_up_m_s2, LIMITS.acc_down_m_s2, LIMITS.err_max_xy_m, LIMITS.err_max_z_m) == (4.0, 3.0, 2.0, 1.0)
    assert (LIMITS.cruise_m_s, LIMITS.vel_up_m_s, LIMITS.vel_down_m_s) == (5.0, 3.0, 1.5), LIMITS


def test_one_axis_reaches_its_speed_in_the_jerk_limited_time():
    axis = JerkLimitedAxis(jerk_max=4.0, acc_max=3.0, vel_max=12.0)
    axis.reset(0.0, 0.0, 0.0)
    t = 0.0
    while axis.vel < 5.0 - 1e-9 and t < 5.0:
        axis.plan(5.0)
        axis.advance(0.004)
        t += 0.004
    # 0 -> 5 m/s: jerk 4 up to 3 m/s^2 (0.75 s), 3 m/s^2, jerk back (0.75 s): 5/3 + 3/4 = 2.417 s,
    # a symmetric profile, so 2.5 m/s on average: 6.04 m
    assert t == pytest.approx(5.0 / 3.0 + 0.75, abs=0.005), t
    assert axis.pos == pytest.approx(2.5 * (5.0 / 3.0 + 0.75), abs=0.02), axis.pos
    assert abs(axis.acc) < 1e-6, axis.acc


def test_synchronised_axes_arrive_together():
    a, b = JerkLimitedAxis(4.0, 3.0, 12.0), JerkLimitedAxis(4.0, 3.0, 12.0)
    a.reset(0.0, 0.0, 0.0)
    b.reset(0.0, 0.0, 0.0)
    a.plan(4.0)
    b.plan(1.0)
    slow_alone = b.total_time_s
    synchronize((a, b))
    assert b.total_time_s == pytest.approx(a.total_time_s, rel=1e-6) and b.total_time_s > slow_alone
    a.advance(a.total_time_s)
    b.advance(b.total_time_s)
    assert (a.vel, b.vel) == (pytest.approx(4.0, abs=1e-6), pytest.approx(1.0, abs=1e-6))


def test_straight_leg_keeps_the_limits_and_stops_on_the_target_without_passing_it():
    rows = fly(started(), (30.0, 0.0, -10.0), seconds=25.0)
    vel, acc = rows[:, 4:7], rows[:, 7:10]
    jerk = np.diff(acc, axis=0) / DT_S
    assert np.max(np.hypot(vel[:, 0], vel[:, 1])) == pytest.approx(5.0, abs=0.02)
    assert np.max(np.abs(acc[:, :2])) <= 3.0 + 1e-9 and np.max(np.abs(jerk)) <= 4.0 + 1e-6
    assert np.max(rows[:, 1]) <= 30.0 + 1e-3, f"passed the target by {np.max(rows[:, 1]) - 30:.4f} m"
    assert np.allclose(rows[-1, 1:4], (30.0, 0.0, -10.0), atol=0.01) and np.all(np.abs(rows[:, 2:4] - (0, -10)) < 1e-9)


def test_px4_speed_constraints():
    # PX4 TrajMath computeMaxSpeedFromDistance: v^2 / (2 a) + v 2 a / j = d + v_final^2 / (2 a)
    v = max_speed_from_distance(4.0, 3.0, 10.0, 1.0)
    assert v * v / 6.0 + v * 1.5 == pytest.approx(10.0 + 1.0 / 6.0)
    assert max_speed_from_distance(4.0, 3.0, 0.0, 1.5) == 1.5
    # computeMaxSpeedInWaypoint: sqrt(a d tan(alpha / 2)); straight on (alpha -> pi) unbounded
    assert max_speed_in_turn(math.pi / 3, 1.5, 2.0) == pytest.approx(math.sqrt(1.5 * 2.0 * math.tan(math.pi / 6)))


def test_corner_is_taken_at_the_turn_speed_and_cut_inside_the_acceptance_circle():
    smoother = started()
    corner, after = (20.0, 0.0, -10.0), (20.0, 20.0, -10.0)
    rows = fly(smoother, corner, after=after, until=lambda sp: math.dist(sp.pos_ned_m[:2], corner[:2]) <= 2.0)
    turn = max_speed_in_turn(math.pi / 2, 0.5 * 3.0, 2.0)    # MPC_XY_TRAJ_P x MPC_ACC_HOR on a 2 m circle
    assert turn == pytest.approx(math.sqrt(3.0))
    assert math.hypot(*rows[-1, 4:6]) == pytest.approx(turn, abs=0.05), rows[-1]
    rows = fly(smoother, after, previous=corner, seconds=6.0)          # the walker moved on
    n, e = rows[:, 1], rows[:, 2]
    outside = np.hypot(n - 20.0, e) > 2.0
    # rejoining the next leg it swings past it by at most 0.15 m (0.11 m: the look-ahead grows with
    # the speed while the path accelerates), and is back within 0.25 m of it outside the circle
    assert np.max(n) <= 20.0 + 0.15, f"past the next leg by {np.max(n) - 20:.3f} m"
    assert np.max(np.abs(n[outside & (e > 0.0)] - 20.0)) <= 0.25, "off the next leg outside the circle"
    assert np.max(np.hypot(rows[:, 4], rows[:, 5])) <= 5.0 + 0.02


def test_a_stop_is_slower_at_the_acceptance_radius_than_a_corner():
    rows = fly(started(), (20.0, 0.0, -10.0), until=lambda sp: 20.0 - sp.pos_ned_m[0] <= 2.0)
    # the trajectory lags PX4's braking curve (1.18 m/s at 2 m) by its jerk ramp
    assert rows[-1, 4] <= max_speed_from_distance(4.0, 3.0, 2.0, 0.0) + 0.1 < math.sqrt(3.0), rows[-1]


@pytest.mark.parametrize("target_d, speed, acc", [(-30.0, 3.0, 4.0), (0.0, 1.5, 3.0)])
def test_vertical_legs_use_the_auto_climb_and_descent_limits(target_d, speed, acc):
    rows = fly(started(), (0.0, 0.0, target_d), seconds=30.0)
    vz, az = rows[:, 6], rows[:, 9]
    assert np.max(np.abs(vz)) == pytest.approx(speed, abs=0.02) and np.max(np.abs(az)) <= acc + 1e-9
    assert rows[-1, 3] == pytest.approx(target_d, abs=0.01) and np.all(rows[:, 1:3] == 0.0)


def test_a_climbing_leg_is_flown_as_a_straight_line():
    target = (30.0, 10.0, -25.0)
    rows = fly(started(), target, seconds=30.0)
    u = np.subtract(target, START) / math.dist(target, START)
    rel = rows[:, 1:4] - START
    off_line = np.linalg.norm(rel - np.outer(rel @ u, u), axis=1)
    # the axes end together, though their profiles differ (MPC_ACC_UP_MAX is not MPC_ACC_HOR)
    assert np.max(off_line) <= 0.15, float(np.max(off_line))
    assert np.max(-rows[:, 6]) <= 3.0 + 1e-6 and np.allclose(rows[-1, 1:4], target, atol=0.02)


def test_the_path_waits_for_a_vehicle_that_falls_behind():
    rows = fly(started(), (30.0, 0.0, -10.0), vehicle=START, seconds=10.0)   # the vehicle never moves
    assert np.max(rows[:, 1]) <= LIMITS.err_max_xy_m + 0.05, float(np.max(rows[:, 1]))


def test_a_reset_from_motion_brakes_then_turns_to_the_target():
    smoother = PathSmoother(LIMITS)
    smoother.reset(START, (0.0, 5.0, 0.0))                  # flying east at 5 m/s, target north
    rows = fly(smoother, (30.0, 0.0, -10.0), seconds=20.0)
    assert np.max(np.abs(rows[:, 7:9])) <= 3.0 + 1e-9
    braking_m = 2.5 * (5.0 / 3.0 + 0.75)        # 5 m/s to rest at 3 m/s^2, jerk 4 m/s^3 (symmetric profile)
    assert np.max(rows[:, 2]) <= braking_m + 0.05 and np.min(rows[:, 2]) >= -0.05, "swung through the leg"
    assert np.allclose(rows[-1, 1:4], (30.0, 0.0, -10.0), atol=0.05), rows[-1]


@pytest.mark.parametrize("argument, value", [
    ("target", (math.nan, 0.0, -10.0)), ("target", (1.0, 2.0)), ("target", "north"), ("vehicle", (0.0, math.inf, 0.0)),
    ("previous", None), ("next", (0.0, 0.0, math.nan)), ("dt", -0.02), ("dt", math.nan), ("dt", None),
    ("speed", math.inf), ("speed", "fast"), ("radius", -1.0),
])
def test_bad_input_is_refused_and_leaves_the_path_as_it_was(argument, value):
    smoother = started()
    fly(smoother, (30.0, 0.0, -10.0), seconds=2.0)
    before = [list(smoother.setpoint.pos_ned_m), list(smoother.setpoint.vel_ned_m_s)]
    args = dict(dt=DT_S, vehicle=START, previous=START, target=(30.0, 0.0, -10.0), next=None, speed=5.0, radius=2.0)
    args[argument] = value
    with pytest.raises(ValueError, match="PathSmoother"):
        smoother.update(args["dt"], args["vehicle"], args["previous"], args["target"], args["next"], args["speed"],
                        args["radius"])
    assert [list(smoother.setpoint.pos_ned_m), list(smoother.setpoint.vel_ned_m_s)] == before
    rows = fly(smoother, (30.0, 0.0, -10.0), seconds=1.0)    # and flies on
    assert rows[-1, 1] > before[0][0]


def test_speed_nan_or_not_positive_is_the_cruise_speed():
    for speed in (math.nan, 0.0, -3.0):
        rows = fly(started(), (60.0, 0.0, -10.0), speed=speed, seconds=8.0)
        assert np.max(rows[:, 4]) == pytest.approx(CFG.mpc_xy_cruise, abs=0.02), speed


def test_limits_are_checked():
    with pytest.raises(ValueError, match="jerk_m_s3"):
        replace(LIMITS, jerk_m_s3=0.0)
    with pytest.raises(ValueError, match="err_max_xy_m"):
        replace(LIMITS, err_max_xy_m=math.nan)
    with pytest.raises(ValueError, match="PathLimits"):
        PathSmoother(LIMITS).limits = {"jerk_m_s3": 4.0}


def test_a_leg_started_below_its_altitude_keeps_its_horizontal_speed():
    """The vehicle is still 0.8 m below the leg (a takeoff just ended) and climbing at 1 m/s: the
    trajectory climbs back at the vertical speed while the horizontal speed reaches cruise (the
    whole vector scaled to the small vertical speed near the altitude held it at 0.4 m/s)."""
    limits = PathLimits.from_config(CommanderConfig.defaults())
    smoother = PathSmoother(limits)
    smoother.reset((0.0, 0.0, -4.2), (0.0, 0.0, -1.0))
    start, target = [0.0, 0.0, -4.2], (50.0, 0.0, -5.0)
    speeds = []
    for _ in range(250):                      # 5 s at 50 Hz, the vehicle on the trajectory
        sp = smoother.update(0.02, sp_pos if speeds else start, start, target, None, 5.0, 2.0)
        sp_pos = list(sp.pos_ned_m)
        speeds.append(math.hypot(sp.vel_ned_m_s[0], sp.vel_ned_m_s[1]))
    assert max(speeds) >= 4.9, f"horizontal speed reached only {max(speeds):.2f} m/s"
    assert abs(sp.pos_ned_m[2] + 5.0) < 0.3, f"altitude {-sp.pos_ned_m[2]:.2f} m, leg at 5 m"
