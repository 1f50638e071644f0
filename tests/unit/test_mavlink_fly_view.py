"""The commands QGroundControl's Fly view sends (as its PX4 plugin encodes them), over the MAVLink
interface to the real commander on a kinematic vehicle: one COMMAND_ACK each, the STATUSTEXT PX4
would send, refusals with a reason; ORBIT_EXECUTION_STATUS while orbiting."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot import events as ev
from autopilot.commander.px4_modes import MAIN_POSCTL, SUB_POSCTL_ORBIT, decode_custom_mode
from autopilot.mavlink.command_location import INT32_MAX, NAN_BITS_AS_INT
from commander_fakes import HOME
from fly_bench import FlyBench, texts
from mavlink_fake_app import of_type

M = mavlink
NAN = math.nan


@pytest.fixture
def fly():
    b = FlyBench()
    yield b
    b.close()


# ---------------------------------------------------------------- NAV_TAKEOFF
def test_takeoff_below_the_minimum_is_accepted_and_says_so(fly):
    assert fly.cmd.request_arm().ok
    result, st = fly.command(M.MAV_CMD_NAV_TAKEOFF, -1, 0, 0, NAN, NAN, NAN, HOME.alt_m + 1.0)   # QGC: 1 m
    assert result == M.MAV_RESULT_ACCEPTED, texts(st)
    assert "Using minimum takeoff altitude: 2.50 m" in texts(st, ev.CRITICAL), texts(st)
    assert fly.cmd.mode_name == "AUTO.TAKEOFF"
    fly.rig.run_until(lambda: fly.cmd.mode_name == "AUTO.LOITER", 20.0)
    fly.rig.run_s(3.0)
    assert abs(fly.rig.altitude_m - 2.5) < 0.2, fly.rig.altitude_m


def test_takeoff_without_an_altitude_uses_the_minimum_with_an_info(fly):
    assert fly.cmd.request_arm().ok
    result, st = fly.command(M.MAV_CMD_NAV_TAKEOFF)
    assert result == M.MAV_RESULT_ACCEPTED and "Using minimum takeoff altitude: 2.50 m" in texts(st, ev.INFO), st


def test_takeoff_relative_frame_below_home_gets_the_minimum_but_absurd_altitudes_stay_refused(fly):
    assert fly.cmd.request_arm().ok
    result, st = fly.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, -3.0, as_int=True,
                             frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    assert result == M.MAV_RESULT_ACCEPTED and "Using minimum takeoff altitude: 2.50 m" in texts(st), texts(st)
    result, st = fly.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 20000.0)
    assert result == M.MAV_RESULT_DENIED and any("outside" in t for t in texts(st)), texts(st)


# ---------------------------------------------------------------- DO_REPOSITION
def test_pause_as_qgc_sends_it_holds_where_the_vehicle_stops(fly):
    fly.take_off()
    result, st = fly.command(M.MAV_CMD_DO_REPOSITION, -1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0)
    assert result == M.MAV_RESULT_ACCEPTED and "Paused: holding position" in texts(st), texts(st)
    assert fly.cmd.mode_name == "AUTO.LOITER" and fly.cmd.status.nav_phase == "hold"


def test_change_altitude_as_qgc_sends_it_keeps_the_position(fly):
    fly.take_off(5.0)
    held = fly.cmd._nav.target_ned_m
    result, _ = fly.command(M.MAV_CMD_DO_REPOSITION, -1, 1, 0)                       # QGC: pause first
    assert result == M.MAV_RESULT_ACCEPTED
    result, st = fly.command(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, NAN, NAN, HOME.alt_m + 12.0)
    assert result == M.MAV_RESULT_ACCEPTED and any(t.endswith("m AMSL here") for t in texts(st)), texts(st)
    fly.rig.run_until(lambda: fly.cmd.status.nav_phase == "hold", 20.0)
    fly.rig.run_s(2.0)
    pos = fly.rig.core.vehicle.pos_ned_m
    assert math.hypot(pos[0] - held[0], pos[1] - held[1]) < 0.3 and abs(fly.rig.altitude_m - 12.0) < 0.3, pos


def test_reposition_command_int_without_a_location_uses_int32_max(fly):
    fly.take_off(5.0)
    result, _ = fly.command(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, 0, 0, 8.0, as_int=True,
                            frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, x=INT32_MAX, y=INT32_MAX)
    assert result == M.MAV_RESULT_ACCEPTED and fly.cmd.status.nav_phase == "reposition"
    assert fly.cmd._nav.target_ned_m[2] == pytest.approx(-8.0)


def test_reposition_nan_bits_sent_as_x_y_is_denied(fly):
    fly.take_off(5.0)
    result, st = fly.command(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, 0, 0, 8.0, as_int=True,
                             x=NAN_BITS_AS_INT, y=NAN_BITS_AS_INT)
    assert result == M.MAV_RESULT_DENIED and any("x/y" in t for t in texts(st)), texts(st)


@pytest.mark.parametrize("flags", [0, NAN, 2, 3])
def test_reposition_without_the_change_mode_flag_is_unsupported_as_px4(fly, flags):
    fly.take_off(5.0)
    result, st = fly.command(M.MAV_CMD_DO_REPOSITION, -1, flags, 0, NAN, NAN, NAN, HOME.alt_m + 9.0)
    assert result == M.MAV_RESULT_UNSUPPORTED and any("param2" in t for t in texts(st)), texts(st)
    assert fly.cmd.status.nav_phase == "hold"


# ---------------------------------------------------------------- DO_CHANGE_SPEED
def test_change_speed_as_qgc_sends_it(fly):
    result, st = fly.command(M.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1, 0)            # ground speed 3 m/s
    assert result == M.MAV_RESULT_ACCEPTED and "Speed 3.0 m/s" in texts(st), texts(st)
    assert fly.cmd._nav.cruise_speed_m_s == 3.0
    result, _ = fly.command(M.MAV_CMD_DO_CHANGE_SPEED, 0, 4.0, -1, 0)             # airspeed: the same speed
    assert result == M.MAV_RESULT_ACCEPTED and fly.cmd._nav.cruise_speed_m_s == 4.0
    result, st = fly.command(M.MAV_CMD_DO_CHANGE_SPEED, 1, -1, -1, 0)             # default again
    assert result == M.MAV_RESULT_ACCEPTED and "Speed 5.0 m/s (MPC_XY_CRUISE)" in texts(st), texts(st)


@pytest.mark.parametrize("params, result, words", [
    ((1, 30.0), M.MAV_RESULT_DENIED, "MPC_XY_VEL_MAX"),
    ((1, math.inf), M.MAV_RESULT_DENIED, "not finite"),
    ((1, -4.0), M.MAV_RESULT_DENIED, "negative"),
    ((2, 1.0), M.MAV_RESULT_UNSUPPORTED, "climb/descent"),
    ((7, 1.0), M.MAV_RESULT_DENIED, "SPEED_TYPE"),
    ((NAN, 1.0), M.MAV_RESULT_DENIED, "SPEED_TYPE"),
])
def test_change_speed_bad_input_is_refused_with_a_reason(fly, params, result, words):
    got, st = fly.command(M.MAV_CMD_DO_CHANGE_SPEED, *params)
    assert got == result and any(words in t for t in texts(st)), (got, texts(st))
    assert fly.cmd._nav.cruise_speed_m_s == 5.0


# ---------------------------------------------------------------- DO_ORBIT
def orbit_as_qgc(fly, radius_m, centre_ned, alt_amsl_m, yaw=M.ORBIT_YAW_BEHAVIOUR_UNCHANGED):
    lat, lon, _ = HOME.to_geodetic(centre_ned)
    return fly.command(M.MAV_CMD_DO_ORBIT, radius_m, NAN, yaw, NAN, 0, 0, alt_amsl_m, as_int=True,
                       frame=M.MAV_FRAME_GLOBAL, x=round(lat * 1e7), y=round(lon * 1e7))


def test_orbit_as_qgc_sends_it_and_orbit_execution_status_at_2_hz(fly):
    fly.take_off(5.0)
    result, st = orbit_as_qgc(fly, 10.0, (15.0, 0.0, 0.0), HOME.alt_m + 6.0)
    assert result == M.MAV_RESULT_ACCEPTED, texts(st)
    assert "Mode POSCTL.ORBIT: 10 m, 1.0 m/s cw, face centre" in texts(st), texts(st)   # PX4's 1 m/s default
    got = fly.run_s(5.0)
    beats = of_type(got, "HEARTBEAT")
    assert beats and all(decode_custom_mode(h.custom_mode) == (MAIN_POSCTL, SUB_POSCTL_ORBIT) for h in beats), beats
    status = of_type(got, "ORBIT_EXECUTION_STATUS")
    assert 9 <= len(status) <= 11, len(status)                                   # 2 Hz for 5 s
    lat, lon, _ = HOME.to_geodetic((15.0, 0.0, 0.0))
    s = status[-1]
    assert s.radius == 10.0 and s.frame == M.MAV_FRAME_GLOBAL and abs(s.z - (HOME.alt_m + 6.0)) < 1e-3, s
    assert abs(s.x - lat * 1e7) <= 1 and abs(s.y - lon * 1e7) <= 1, (s, lat, lon)
    # a new DO_ORBIT while orbiting: counter-clockwise, 2 m/s, the rest kept
    result, st = fly.command(M.MAV_CMD_DO_ORBIT, -10.0, 2.0)
    assert result == M.MAV_RESULT_ACCEPTED and "Orbit: 10 m, 2.0 m/s ccw, face centre" in texts(st), texts(st)
    s = of_type(fly.run_s(1.0), "ORBIT_EXECUTION_STATUS")[-1]
    assert s.radius == -10.0 and abs(s.x - lat * 1e7) <= 1, s
    # leaving: no more ORBIT_EXECUTION_STATUS
    result, _ = fly.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 3)     # Hold
    assert result == M.MAV_RESULT_ACCEPTED and fly.cmd.mode_name == "AUTO.LOITER"
    assert not of_type(fly.run_s(2.0), "ORBIT_EXECUTION_STATUS")


def test_orbit_command_long_without_a_centre_circles_where_the_vehicle_is(fly):
    fly.take_off(5.0)
    here = fly.rig.core.vehicle.pos_ned_m.copy()
    result, _ = fly.command(M.MAV_CMD_DO_ORBIT, 5.0, 1.0, 0, NAN, NAN, NAN, NAN)
    assert result == M.MAV_RESULT_ACCEPTED
    centre = fly.cmd._nav.orbit_centre_ned_m
    assert centre == pytest.approx(tuple(here), abs=0.05), (centre, here)


@pytest.mark.parametrize("params, words", [
    ((NAN, 3.0), "no radius given"),
    ((0.5, 3.0), "Orbit radius limit exceeded"),
    ((-1500.0, 3.0), "Orbit radius limit exceeded"),
    ((math.inf, 3.0), "not finite"),
    ((10.0, -math.inf), "not finite"),
    ((10.0, 3.0, 6.0), "yaw behaviour"),
    ((10.0, 3.0, 0, NAN, 91.0, 0.0), "not valid"),
    ((10.0, 3.0, 0, NAN, NAN, NAN, math.inf), "not finite"),
])
def test_orbit_bad_input_is_denied_with_a_reason(fly, params, words):
    fly.take_off(5.0)
    result, st = fly.command(M.MAV_CMD_DO_ORBIT, *params)
    assert result == M.MAV_RESULT_DENIED and any(words in t for t in texts(st)), texts(st)
    assert fly.cmd.mode_name == "AUTO.LOITER" and fly.cmd.orbit_status is None


def test_orbit_on_the_ground_is_denied(fly):
    result, st = fly.command(M.MAV_CMD_DO_ORBIT, 10.0, 2.0)
    assert result == M.MAV_RESULT_DENIED and "Orbit denied: not flying (take off first)" in texts(st), texts(st)
