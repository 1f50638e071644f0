"""What QGroundControl's Fly view asks, answered by the commander as PX4 does: takeoff below the
minimum, a reposition without a location (Change Altitude, Pause), DO_CHANGE_SPEED, DO_ORBIT.
Kinematic vehicle (commander_fakes.PointMassVehicle); sim time at 250 Hz."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot import events as ev
from autopilot.commander.px4_modes import MAIN_POSCTL, SUB_POSCTL_ORBIT
from autopilot.commander.takeoff_altitude import takeoff_target
from autopilot.navigator.cruise_speed import cruise_speed_problem
from commander_fakes import HOME, Rig

NAN = math.nan


def flying(alt_m: float = 5.0, overrides=None) -> Rig:
    rig = Rig(overrides).ready()
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff_above_home(alt_m).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.run_s(1.0)
    return rig


def events_of(rig: Rig, severity: int | None = None) -> list[str]:
    return [e.text for e in rig.recorder.events if severity is None or e.severity == severity]


def horizontal_speed(rig: Rig) -> float:
    v = rig.core.vehicle.vel_ned_m_s
    return math.hypot(v[0], v[1])


# ---------------------------------------------------------------- takeoff
@pytest.mark.parametrize("requested_m, height_m, severity", [
    (NAN, 2.5, ev.INFO),          # none given: PX4 "only notify"
    (1.0, 2.5, ev.CRITICAL),      # below: raised and complained about
    (2.45, 2.5, None),            # within 0.1 m of the minimum: raised quietly
    (6.0, 6.0, None),
])
def test_takeoff_target_minimum_and_its_notice(requested_m, height_m, severity):
    target = takeoff_target(requested_m, 2.5, 0.02)
    assert target.height_m == height_m, target
    if severity is None:
        assert target.notices == (), target
    else:
        assert [(n.severity, n.text) for n in target.notices] == [(severity, "Using minimum takeoff altitude: 2.50 m")]


def test_takeoff_below_the_minimum_climbs_to_mis_takeoff_alt():
    rig = Rig({"MIS_TAKEOFF_ALT": 3.0}).ready()
    assert rig.cmd.request_arm().ok
    result = rig.cmd.request_takeoff(rig.cmd.home.alt_m + 1.0)
    assert result.ok and rig.cmd.mode_name == "AUTO.TAKEOFF", result
    assert "Using minimum takeoff altitude: 3.00 m" in events_of(rig, ev.CRITICAL), events_of(rig)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.run_s(3.0)
    assert abs(rig.altitude_m - 3.0) < 0.2, rig.altitude_m


def test_takeoff_in_the_air_below_the_vehicle_does_not_descend():
    rig = flying(8.0)
    assert rig.cmd.request_takeoff(rig.cmd.home.alt_m + 4.0).ok
    assert "Already higher than takeoff altitude" in events_of(rig, ev.CRITICAL), events_of(rig)
    rig.run_s(3.0)
    assert abs(rig.altitude_m - 8.0) < 0.3, rig.altitude_m


# ---------------------------------------------------------------- reposition without a location
def test_reposition_with_only_an_altitude_keeps_the_held_point():
    rig = flying(5.0)
    held = rig.cmd._nav.target_ned_m
    result = rig.cmd.request_reposition(NAN, NAN, rig.cmd.home.alt_m + 9.0)
    assert result.ok and rig.cmd.status.nav_phase == "reposition", result
    assert any(t.startswith("Reposition to ") and t.endswith("m AMSL here") for t in events_of(rig)), events_of(rig)
    rig.run_until(lambda: rig.cmd.status.nav_phase == "hold", 15.0)
    rig.run_s(2.0)
    pos = rig.core.vehicle.pos_ned_m
    drift_m = math.hypot(pos[0] - held[0], pos[1] - held[1])
    assert drift_m < 0.2 and abs(rig.altitude_m - 9.0) < 0.3, (drift_m, rig.altitude_m)


def test_pause_stops_a_reposition_where_the_vehicle_can_stop():
    rig = flying(5.0)
    lat, lon, _ = HOME.to_geodetic((60.0, 0.0, 0.0))
    assert rig.cmd.request_reposition(lat, lon, NAN, 5.0).ok
    rig.run_until(lambda: horizontal_speed(rig) > 4.5, 10.0)
    north_at_pause = rig.core.vehicle.pos_ned_m[0]
    result = rig.cmd.request_reposition(NAN, NAN, NAN, -1.0, NAN)          # QGC's Pause
    assert result.ok and rig.cmd.status.nav_phase == "hold" and rig.cmd.mode_name == "AUTO.LOITER", result
    assert "Paused: holding position" in events_of(rig), events_of(rig)
    rig.run_s(8.0)
    travelled_m = rig.core.vehicle.pos_ned_m[0] - north_at_pause
    # the stopping point at 3 m/s^2 from <= 5 m/s is at most 4.2 m ahead
    assert 0.0 < travelled_m < 5.0 and horizontal_speed(rig) < 0.2, (travelled_m, horizontal_speed(rig))


def test_pause_on_the_ground_is_hold_and_an_altitude_change_there_is_refused():
    rig = Rig().ready()
    assert rig.cmd.request_reposition(NAN, NAN, NAN, -1.0, NAN).ok and rig.cmd.mode_name == "AUTO.LOITER"
    refused = rig.cmd.request_reposition(NAN, NAN, rig.cmd.home.alt_m + 10.0)
    assert not refused.ok and refused.reason == "Reposition denied: not flying (take off first)", refused


@pytest.mark.parametrize("lat, lon, alt", [(NAN, 8.5, NAN), (47.4, NAN, 500.0), (NAN, NAN, math.inf)])
def test_reposition_half_a_location_or_an_infinite_altitude_is_refused(lat, lon, alt):
    rig = flying(5.0)
    refused = rig.cmd.request_reposition(lat, lon, alt)
    assert not refused.ok and "not valid" in refused.reason and rig.cmd.status.nav_phase == "hold", refused


# ---------------------------------------------------------------- DO_CHANGE_SPEED
@pytest.mark.parametrize("speed, words", [(12.5, "MPC_XY_VEL_MAX"), (math.inf, "not finite"), (-3.0, "negative")])
def test_change_speed_out_of_range_is_refused(speed, words):
    assert words in cruise_speed_problem(speed, 12.0)
    rig = Rig().ready()
    refused = rig.cmd.request_change_speed(speed)
    assert not refused.ok and words in refused.reason and rig.cmd._nav.cruise_speed_m_s == 5.0, refused


def test_change_speed_during_a_reposition_and_back_to_the_default():
    rig = flying(5.0)
    lat, lon, _ = HOME.to_geodetic((120.0, 0.0, 0.0))
    assert rig.cmd.request_reposition(lat, lon).ok
    rig.run_s(6.0)
    assert abs(horizontal_speed(rig) - 5.0) < 0.3, horizontal_speed(rig)      # MPC_XY_CRUISE
    assert rig.cmd.request_change_speed(2.0).ok and "Speed 2.0 m/s" in events_of(rig)
    rig.run_s(4.0)
    assert abs(horizontal_speed(rig) - 2.0) < 0.2, horizontal_speed(rig)
    assert rig.cmd.request_change_speed(-1.0).ok and rig.cmd._nav.cruise_speed_m_s == 5.0
    assert "Speed 5.0 m/s (MPC_XY_CRUISE)" in events_of(rig)


def test_change_speed_applies_to_the_return_and_a_takeoff_resets_it():
    rig = flying(5.0, {"RTL_RETURN_ALT": 5.0})
    rig.core.vehicle.pos_ned_m[:2] = (60.0, 0.0)         # as if flown 60 m north
    assert rig.cmd.request_mode(MAIN_POSCTL, 0).ok        # holds there
    rig.run_s(1.0)
    assert rig.cmd.request_change_speed(3.0).ok and rig.cmd.request_rtl().ok
    rig.run_until(lambda: rig.cmd.status.nav_phase == "rtl_return", 10.0)
    rig.run_s(8.0)
    assert abs(horizontal_speed(rig) - 3.0) < 0.2, horizontal_speed(rig)
    rig.cmd._nav.start_takeoff(5.0)
    assert rig.cmd._nav.cruise_speed_m_s == 5.0


# ---------------------------------------------------------------- DO_ORBIT
def test_orbit_refused_on_the_ground_and_for_bad_shapes():
    rig = Rig().ready()
    refused = rig.cmd.request_orbit(10.0, 3.0)
    assert not refused.ok and refused.reason == "Orbit denied: not flying (take off first)", refused
    rig = flying(5.0)
    for args, words in (((NAN, 3.0), "no radius given"), ((0.5, 3.0), "Orbit radius limit exceeded"),
                        ((2000.0, 3.0), "Orbit radius limit exceeded"), ((10.0, math.inf), "not finite"),
                        ((10.0, 3.0, 9.0), "yaw behaviour"), ((10.0, 3.0, 0.0, 95.0, 8.5), "not valid"),
                        ((10.0, 3.0, 0.0, 47.4, NAN), "not valid")):
        refused = rig.cmd.request_orbit(*args)
        assert not refused.ok and words in refused.reason, (args, refused)
        assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.orbit_status is None, (args, rig.cmd.mode_name)


def test_orbit_flies_the_circle_in_posctl_orbit_and_reports_it():
    rig = flying(5.0)
    centre_ned = np.array([20.0, 0.0, -5.0])
    lat, lon, alt = HOME.to_geodetic(centre_ned)
    result = rig.cmd.request_orbit(-8.0, 2.0, 0.0, lat, lon, alt)           # counter-clockwise
    assert result.ok and (rig.cmd.main_mode, rig.cmd.sub_mode) == (MAIN_POSCTL, SUB_POSCTL_ORBIT), result
    assert rig.cmd.mode_name == "POSCTL.ORBIT" and rig.cmd.status.sub_mode == SUB_POSCTL_ORBIT
    assert "Mode POSCTL.ORBIT: 8 m, 2.0 m/s ccw, face centre" in events_of(rig), events_of(rig)
    status = rig.cmd.orbit_status
    assert status.radius_m == -8.0 and status.yaw_behaviour == 0, status
    assert (status.lat_deg, status.lon_deg) == pytest.approx((lat, lon), abs=1e-8) and status.alt_m == pytest.approx(alt)
    rig.run_until(lambda: not rig.cmd._nav._orbit.approaching, 15.0)
    angles, radii = [], []
    for _ in range(40):
        rig.run_s(0.5)
        d = rig.core.vehicle.pos_ned_m - centre_ned
        angles.append(math.atan2(d[1], d[0]))
        radii.append(math.hypot(d[0], d[1]))
    turned = np.unwrap(angles)
    assert turned[-1] - turned[0] < -0.8 * 19.5 * 2.0 / 8.0, "counter-clockwise at ~2 m/s"
    assert max(abs(r - 8.0) for r in radii[4:]) < 0.6, radii
    assert rig.cmd.landed_state == 2 and rig.cmd.status.nav_phase == "orbit"


def test_a_new_orbit_command_while_orbiting_changes_only_what_it_gives():
    rig = flying(5.0)
    lat, lon, alt = HOME.to_geodetic((15.0, 0.0, -5.0))
    assert rig.cmd.request_orbit(10.0, 1.0, 0.0, lat, lon, alt).ok
    rig.run_s(5.0)
    assert rig.cmd.request_orbit(NAN, 3.0, 3.0).ok                            # speed and yaw only
    assert "Orbit: 10 m, 3.0 m/s cw, face tangent" in events_of(rig), events_of(rig)
    status = rig.cmd.orbit_status
    assert status.radius_m == 10.0 and status.yaw_behaviour == 3 and status.lat_deg == pytest.approx(lat), status
    limited = rig.cmd.request_orbit(2.0, NAN)                                # 3 m/s on 2 m: sqrt(2 * 2) m/s
    assert limited.ok and "Orbit speed limited to 2.0 m/s at 2 m" in events_of(rig, ev.WARNING), events_of(rig)


def test_any_other_mode_leaves_the_orbit():
    rig = flying(5.0)
    assert rig.cmd.request_orbit(10.0, 2.0).ok
    rig.run_s(2.0)
    assert rig.cmd.request_mode(MAIN_POSCTL, 0).ok and rig.cmd.mode_name == "POSCTL"
    assert rig.cmd.orbit_status is None and rig.cmd.status.nav_phase == "hold"
    assert rig.cmd.request_orbit(10.0, 2.0).ok and rig.cmd.request_hold().ok and rig.cmd.orbit_status is None
