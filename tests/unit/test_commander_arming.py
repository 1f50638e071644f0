"""Commander arming: preflight refusals naming the failing check, force arm/disarm, mode limits."""
from __future__ import annotations

import pytest

from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_LAND, SUB_AUTO_RTL
from commander_fakes import Rig, healthy_flags


@pytest.mark.parametrize("flag, check_name", [
    ("gyro_ok", "gyro"), ("accel_ok", "accel"), ("mag_ok", "mag"), ("baro_ok", "baro"),
    ("gps_ok", "GPS quality"), ("attitude_ok", "attitude estimate"),
    ("converged", "estimator"),
])
def test_arming_refused_naming_the_unhealthy_check(flag, check_name):
    rig = Rig(flags=healthy_flags(**{flag: False}))
    rig.run_s(1.0)
    result = rig.cmd.request_arm()
    assert not result.ok and not rig.cmd.armed, result
    assert result.reason.startswith(f"Arming denied: {check_name}:"), result.reason
    assert result.reason in rig.recorder.texts("refusal"), rig.recorder.texts()


def test_arming_refused_without_position_names_position_then_home():
    rig = Rig(flags=healthy_flags(position_ok=False, position_xy_ok=False))
    rig.run_s(1.0)
    result = rig.cmd.request_arm()
    assert result.reason.startswith("Arming denied: position estimate:"), result.reason
    assert rig.cmd.home is None, "home must not be set without a valid position"


def test_arming_refused_without_gps_fix_and_with_2d_fix():
    rig = Rig(gps_fix_type=-1)
    rig.run_s(1.0)
    assert rig.cmd.request_arm().reason == "Arming denied: GPS fix: no GPS data"
    rig.gps_fix_type = 2
    rig.run_s(0.5)
    assert rig.cmd.request_arm().reason == "Arming denied: GPS fix: fix type 2, need 3D"
    rig.gps_fix_type = -1   # fixes stop: the last one ages past the 1 s timeout
    rig.run_s(1.5)
    reason = rig.cmd.request_arm().reason
    assert reason.startswith("Arming denied: GPS fix: last fix") and "s old" in reason, reason


def test_on_ground_truth_no_gps_is_needed_to_arm_and_the_other_checks_stand():
    rig = Rig(gps_fix_type=-1)            # no HIL_GPS at all, as several simulators' bridges send
    rig.core.needs_gps = False            # FlightCore on ground truth (HIL_STATE_QUATERNION)
    rig.run_s(1.0)
    gps_check = next(c for c in rig.cmd.status.checks if c.name == "GPS fix")
    assert gps_check.ok, gps_check
    result = rig.cmd.request_arm()
    assert result.ok and rig.cmd.armed and rig.cmd.home is not None, result
    stale = Rig(gps_fix_type=-1, flags=healthy_flags(position_ok=False))   # the truth stopped arriving
    stale.core.needs_gps = False
    stale.run_s(1.0)
    assert stale.cmd.request_arm().reason == "Arming denied: position estimate: not valid"


def test_arming_passes_with_healthy_checks_and_sets_home():
    rig = Rig().ready()
    status = rig.cmd.status
    assert status.checks_ok, [c for c in status.checks if not c.ok]
    result = rig.cmd.request_arm()
    assert result.ok and rig.cmd.armed, result
    assert rig.core.reset_count == 1, "arming must reset the control integrators"
    assert "Armed" in rig.recorder.texts("arming")
    assert abs(rig.cmd.home.lat_deg - 47.397742) < 1e-6, rig.cmd.home


def test_force_arm_bypasses_checks_and_force_disarm_works_in_air():
    rig = Rig(flags=healthy_flags(mag_ok=False)).ready()
    assert not rig.cmd.request_arm().ok
    assert rig.cmd.request_arm(force=True).ok and rig.cmd.armed
    assert rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.altitude_m > 2.0, 10.0)
    refused = rig.cmd.request_disarm()
    assert not refused.ok and refused.reason == "Disarming denied: not landed" and rig.cmd.armed, refused
    assert rig.cmd.request_disarm(force=True).ok and not rig.cmd.armed


def test_arming_refused_in_land_and_rtl_modes():
    for sub in (SUB_AUTO_LAND, SUB_AUTO_RTL):
        rig = Rig().ready()
        assert rig.cmd.request_mode(MAIN_AUTO, sub).ok
        result = rig.cmd.request_arm()
        assert not result.ok and "does not allow arming" in result.reason, result


def test_disarm_on_ground_and_repeated_requests():
    rig = Rig().ready()
    assert rig.cmd.request_disarm().reason == "already disarmed"
    assert rig.cmd.request_arm().ok
    assert rig.cmd.request_arm().reason == "already armed"
    rig.run_s(0.5)
    assert rig.cmd.landed
    assert rig.cmd.request_disarm().ok and not rig.cmd.armed


@pytest.mark.parametrize("roll_deg, pitch_deg, expected", [
    (180.0, 0.0, "Arming denied: attitude failure: roll 180 deg beyond FD_FAIL_R 60 deg"),
    (-75.0, 0.0, "Arming denied: attitude failure: roll -75 deg beyond FD_FAIL_R 60 deg"),
    (0.0, 70.0, "Arming denied: attitude failure: pitch 70 deg beyond FD_FAIL_P 60 deg"),
])
def test_arming_refused_while_lying_tilted_or_upside_down(roll_deg, pitch_deg, expected):
    import math
    rig = Rig().ready()
    rig.core.vehicle.roll_rad, rig.core.vehicle.pitch_rad = math.radians(roll_deg), math.radians(pitch_deg)
    rig.run_s(0.2)
    failing = [c for c in rig.cmd.status.checks if not c.ok]
    assert [c.name for c in failing] == ["attitude failure"], failing
    result = rig.cmd.request_arm()
    assert not result.ok and not rig.cmd.armed, result
    assert result.reason.startswith(expected), result.reason
    assert result.reason in rig.recorder.texts("refusal"), rig.recorder.texts()


def test_tilt_within_the_limits_or_check_disabled_arms():
    import math
    rig = Rig().ready()
    rig.core.vehicle.roll_rad = math.radians(55.0)      # below FD_FAIL_R 60 deg
    rig.run_s(0.2)
    assert rig.cmd.request_arm().ok
    rig = Rig(overrides={"FD_FAIL_R": 0, "FD_FAIL_P": 0}).ready()   # 0 disables (PX4)
    rig.core.vehicle.roll_rad = math.pi
    rig.run_s(0.2)
    result = rig.cmd.request_arm()
    assert result.ok, result
