"""The orbit task's math against closed forms (autopilot/navigator/orbit.py, PX4 FlightTaskOrbit)
and the request resolution (autopilot/commander/orbit_request.py)."""
from __future__ import annotations

import math

import pytest

from autopilot.commander.orbit_request import describe, resolve_orbit
from autopilot.commander.params import CommanderConfig
from autopilot.navigator.orbit import (
    ACCEL_MAX_M_S2, DEFAULT_SPEED_M_S, RADIUS_MIN_M, SPEED_MAX_M_S, YAW_FRONT_TANGENT, YAW_FRONT_TO_CENTRE,
    YAW_HOLD_INITIAL_HEADING, YAW_RC_CONTROLLED, YAW_SLEW_RAD_S, YAW_UNCONTROLLED, OrbitShape, OrbitTask,
    circle_yaw_rad, sanitize,
)
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track

CFG = CommanderConfig.defaults()
RAD_MAX_M = CFG.mc_orbit_rad_max
DT_S = 0.02


def _angle_deg(a_rad: float, b_rad: float) -> float:
    """a - b wrapped to [-180, 180) deg."""
    return (math.degrees(a_rad - b_rad) + 180.0) % 360.0 - 180.0


def test_sanitize_clips_radius_and_speed_and_keeps_the_centripetal_acceleration_limit():
    assert sanitize(0.2, 0.5, RAD_MAX_M) == (RADIUS_MIN_M, 0.5)
    assert sanitize(5000.0, 1.0, RAD_MAX_M) == (RAD_MAX_M, 1.0)
    radius, speed = sanitize(10.0, 3.0, RAD_MAX_M)              # 0.9 m/s^2 < 2 m/s^2: unchanged
    assert (radius, speed) == (10.0, 3.0)
    radius, speed = sanitize(10.0, -8.0, RAD_MAX_M)             # v^2 / r = 6.4 m/s^2: lowered to sqrt(a r)
    assert speed == pytest.approx(-math.sqrt(ACCEL_MAX_M_S2 * 10.0)), speed
    radius, speed = sanitize(500.0, 25.0, RAD_MAX_M)            # speed cap first
    assert speed == SPEED_MAX_M_S, speed


@pytest.mark.parametrize("behaviour, c2p, clockwise, expected_deg", [
    (YAW_FRONT_TO_CENTRE, (10.0, 0.0), True, 180.0),     # north of the centre: face south
    (YAW_FRONT_TO_CENTRE, (0.0, -10.0), True, 90.0),     # west of it: face east
    (YAW_FRONT_TANGENT, (10.0, 0.0), True, 90.0),        # north, clockwise: flying east
    (YAW_FRONT_TANGENT, (10.0, 0.0), False, -90.0),      # counter-clockwise: flying west
    (YAW_HOLD_INITIAL_HEADING, (10.0, 0.0), True, 33.0),
])
def test_circle_yaw_per_behaviour(behaviour, c2p, clockwise, expected_deg):
    yaw = circle_yaw_rad(behaviour, c2p[0], c2p[1], clockwise, math.radians(33.0))
    assert abs(_angle_deg(yaw, math.radians(expected_deg))) < 1e-9, (math.degrees(yaw), expected_deg)


@pytest.mark.parametrize("behaviour", [YAW_UNCONTROLLED, YAW_RC_CONTROLLED])
def test_uncontrolled_and_rc_yaw_give_no_yaw_setpoint(behaviour):
    assert math.isnan(circle_yaw_rad(behaviour, 10.0, 0.0, True, 0.3))


def _orbit_at(pos, centre, shape, yaw_rad=0.0):
    task = OrbitTask(Track(), SetpointWriter())
    task.apply(pos, yaw_rad, centre, shape, True, CFG.nav_mc_alt_rad)
    return task


def test_on_the_circle_velocity_tangent_plus_radial_correction_and_centripetal_feed_forward():
    shape = OrbitShape(10.0, 3.0, YAW_FRONT_TO_CENTRE)
    task = _orbit_at((11.0, 0.0, -5.0), (0.0, 0.0, -5.0), shape, yaw_rad=math.pi)
    sp = task.fly(DT_S, CFG, (11.0, 0.0, -5.0), math.pi)    # 1 m outside: on the circle (within 2 m)
    assert not task.approaching
    assert math.isnan(sp.pos_ned_m[0]) and math.isnan(sp.pos_ned_m[1]) and sp.pos_ned_m[2] == -5.0, sp
    # tangent: clockwise at north is east, 3 m/s; radial: (10 - 11) m -> 1 m/s toward the centre
    assert sp.vel_ned_m_s[0] == pytest.approx(-1.0) and sp.vel_ned_m_s[1] == pytest.approx(3.0), sp.vel_ned_m_s
    assert sp.acc_ned_m_s2[0] == pytest.approx(-0.9) and sp.acc_ned_m_s2[1] == pytest.approx(0.0), sp.acc_ned_m_s2
    assert sp.yawspeed_rad_s == pytest.approx(0.3) and abs(_angle_deg(sp.yaw_rad, math.pi)) < 1e-9, sp


def test_counter_clockwise_orbit_flies_the_other_way_and_reports_a_negative_radius():
    shape = OrbitShape(10.0, -3.0, YAW_FRONT_TANGENT)
    task = _orbit_at((10.0, 0.0, -5.0), (0.0, 0.0, -5.0), shape, yaw_rad=-math.pi / 2)
    sp = task.fly(DT_S, CFG, (10.0, 0.0, -5.0), -math.pi / 2)
    assert sp.vel_ned_m_s[1] == pytest.approx(-3.0) and sp.yawspeed_rad_s == pytest.approx(-0.3), sp
    assert shape.signed_radius_m == -10.0


def test_approach_flies_to_the_closest_point_of_the_circle_facing_the_centre():
    shape = OrbitShape(10.0, 3.0, YAW_FRONT_TO_CENTRE)
    task = _orbit_at((30.0, 0.0, -5.0), (0.0, 0.0, -8.0), shape, yaw_rad=math.pi)
    assert task.approaching and task._track.target == [10.0, 0.0, -8.0], task._track.target
    sp = task.fly(DT_S, CFG, (30.0, 0.0, -5.0), math.pi)
    assert sp.vel_ned_m_s[0] < 0.0 and sp.max_speed_xy_m_s == CFG.mpc_xy_cruise, sp
    assert abs(_angle_deg(sp.yaw_rad, math.pi)) < 1e-9, sp


def test_a_vehicle_at_the_centre_flies_out_along_its_heading():
    shape = OrbitShape(5.0, 1.0, YAW_FRONT_TO_CENTRE)
    task = _orbit_at((3.0, 4.0, -5.0), (3.0, 4.0, -5.0), shape, yaw_rad=math.pi / 2)     # facing east
    assert task._track.target == pytest.approx([3.0, 9.0, -5.0]), task._track.target


def test_a_new_orbit_centres_on_the_vehicle_and_a_change_keeps_the_centre():
    shape = OrbitShape(10.0, 3.0, YAW_FRONT_TO_CENTRE)
    task = OrbitTask(Track(), SetpointWriter())
    nan3 = (math.nan, math.nan, math.nan)
    task.apply((1.0, 2.0, -6.0), 0.0, nan3, shape, True, CFG.nav_mc_alt_rad)
    assert task.centre_ned_m == [1.0, 2.0, -6.0]
    task.apply((11.0, 2.0, -6.0), 0.0, (math.nan, math.nan, -9.0), OrbitShape(10.0, 2.0, YAW_UNCONTROLLED), False,
               CFG.nav_mc_alt_rad)
    assert task.centre_ned_m == [1.0, 2.0, -9.0] and task.approaching       # 3 m below: approach again


def test_yaw_setpoint_slews_at_mpc_yawrauto_max():
    shape = OrbitShape(10.0, 1.0, YAW_HOLD_INITIAL_HEADING)
    task = _orbit_at((10.0, 0.0, -5.0), (0.0, 0.0, -5.0), shape, yaw_rad=0.0)
    task._initial_yaw_rad = math.pi / 2                         # a 90 deg turn asked for
    yaws = [task.fly(DT_S, CFG, (10.0, 0.0, -5.0), 0.0).yaw_rad for _ in range(10)]
    steps = [b - a for a, b in zip([0.0] + yaws, yaws)]
    assert all(s == pytest.approx(YAW_SLEW_RAD_S * DT_S) for s in steps), steps


def test_resolve_a_new_orbit_needs_a_radius_in_range():
    assert resolve_orbit(None, math.nan, 3.0, 0.0, RAD_MAX_M, 0).refusal == "Orbit denied: no radius given"
    low = resolve_orbit(None, 0.5, 3.0, 0.0, RAD_MAX_M, 0)
    assert low.shape is None and low.refusal.startswith("Orbit radius limit exceeded"), low
    high = resolve_orbit(None, -2000.0, 3.0, 0.0, RAD_MAX_M, 0)
    assert high.shape is None and "2000" in high.refusal, high
    for bad in ((math.inf, 3.0, 0.0), (10.0, -math.inf, 0.0), (10.0, 3.0, math.inf)):
        r = resolve_orbit(None, *bad, RAD_MAX_M, 0)
        assert r.shape is None and "not finite" in r.refusal, (bad, r)
    for yaw in (6.0, 1.5, -1.0):
        r = resolve_orbit(None, 10.0, 3.0, yaw, RAD_MAX_M, 0)
        assert r.shape is None and "yaw behaviour" in r.refusal, (yaw, r)


def test_resolve_defaults_keeps_and_limits_as_px4():
    new = resolve_orbit(None, -20.0, math.nan, math.nan, RAD_MAX_M, YAW_FRONT_TANGENT).shape
    assert new == OrbitShape(20.0, -DEFAULT_SPEED_M_S, YAW_FRONT_TANGENT), new    # ccw, 1 m/s, MC_ORBIT_YAW_MOD
    kept = resolve_orbit(new, math.nan, 2.0, 5.0, RAD_MAX_M, 0).shape           # radius, direction, yaw kept
    assert kept == OrbitShape(20.0, -2.0, YAW_FRONT_TANGENT), kept
    reversed_ = resolve_orbit(kept, math.nan, -2.0, math.nan, RAD_MAX_M, 0).shape   # PX4: sign * speed
    assert reversed_.speed_m_s == 2.0, reversed_
    limited = resolve_orbit(None, 10.0, 10.0, 0.0, RAD_MAX_M, 0)
    assert limited.shape.speed_m_s == pytest.approx(math.sqrt(20.0)), limited
    assert [n.text for n in limited.notices] == ["Orbit speed limited to 4.5 m/s at 10 m"], limited.notices
    assert describe(limited.shape) == "10 m, 4.5 m/s cw, face centre"
