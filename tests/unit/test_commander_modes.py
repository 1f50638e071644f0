"""Commander modes: PX4 encoding, supported transitions, named refusals, takeoff -> hold, land, RTL."""
from __future__ import annotations

import math

import pytest

from autopilot.commander.status import (
    LANDED_STATE_IN_AIR, LANDED_STATE_LANDING, LANDED_STATE_ON_GROUND, LANDED_STATE_TAKEOFF,
)
from autopilot.commander.px4_modes import (
    MAIN_ACRO, MAIN_ALTCTL, MAIN_AUTO, MAIN_MANUAL, MAIN_OFFBOARD, MAIN_POSCTL, MAIN_RATTITUDE_LEGACY,
    MAIN_STABILIZED, MAIN_TERMINATION,
    SUB_AUTO_LAND, SUB_AUTO_LOITER, SUB_AUTO_MISSION, SUB_AUTO_READY, SUB_AUTO_RTL, SUB_AUTO_TAKEOFF,
)
from autopilot.params.definitions import all_param_defs
from autopilot.params.store import ParamStore
from commander_fakes import Rig, healthy_flags


def test_px4_mode_numbers():
    assert (MAIN_MANUAL, MAIN_ALTCTL, MAIN_POSCTL, MAIN_AUTO, MAIN_ACRO, MAIN_OFFBOARD, MAIN_STABILIZED) \
        == (1, 2, 3, 4, 5, 6, 7)
    assert (SUB_AUTO_READY, SUB_AUTO_TAKEOFF, SUB_AUTO_LOITER, SUB_AUTO_MISSION, SUB_AUTO_RTL, SUB_AUTO_LAND) \
        == (1, 2, 3, 4, 5, 6)


def test_boots_in_hold():
    rig = Rig()
    assert (rig.cmd.main_mode, rig.cmd.sub_mode) == (MAIN_AUTO, SUB_AUTO_LOITER)
    assert rig.cmd.status.mode_name == "AUTO.LOITER"


@pytest.mark.parametrize("main, sub, name", [
    (MAIN_RATTITUDE_LEGACY, 0, "RATTITUDE"), (MAIN_TERMINATION, 0, "TERMINATION"),
    (MAIN_AUTO, SUB_AUTO_READY, "AUTO.READY"),
])
def test_unsupported_modes_refused_by_name(main, sub, name):
    rig = Rig().ready()
    result = rig.cmd.request_mode(main, sub)
    assert not result.ok and result.reason == f"Mode {name} not supported", result
    assert result.reason in rig.recorder.texts("refusal")
    assert rig.cmd.mode_name == "AUTO.LOITER"


def test_position_modes_need_a_position_estimate():
    rig = Rig(flags=healthy_flags(position_ok=False))
    rig.run_s(0.5)
    result = rig.cmd.request_mode(MAIN_POSCTL, 0)
    assert not result.ok and result.reason == "Mode POSCTL denied: no valid position estimate", result
    result = rig.cmd.request_rtl()
    assert not result.ok and "AUTO.RTL denied" in result.reason, result


def test_mode_changes_go_to_the_event_bus():
    rig = Rig().ready()
    assert rig.cmd.request_mode(MAIN_POSCTL, 0).ok
    assert rig.cmd.mode_name == "POSCTL" and "Mode POSCTL" in rig.recorder.texts("mode")
    assert rig.cmd.request_mode(MAIN_POSCTL, 0).reason == "already in POSCTL"
    assert rig.cmd.request_hold().ok and rig.cmd.mode_name == "AUTO.LOITER"


def test_takeoff_climbs_then_holds_as_px4():
    rig = Rig().ready()
    assert rig.cmd.request_arm().ok
    result = rig.cmd.request_takeoff_above_home(10.0)
    assert result.ok and rig.cmd.mode_name == "AUTO.TAKEOFF", result
    rig.run_s(1.0)
    assert rig.cmd.landed_state == LANDED_STATE_TAKEOFF, rig.cmd.status
    took_s = rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    # 10 m at MPC_TKO_SPEED 1.5 m/s is 6.7 s; completion within NAV_MC_ALT_RAD 0.8 m
    assert 4.5 < took_s + 1.0 < 9.0, f"takeoff took {took_s + 1.0:.2f} s"
    assert abs(rig.altitude_m - 10.0) < 0.8, rig.altitude_m
    rig.run_s(5.0)
    assert abs(rig.altitude_m - 10.0) < 0.2, f"hold after takeoff drifted to {rig.altitude_m:.2f} m"
    assert rig.cmd.landed_state == LANDED_STATE_IN_AIR
    assert "Mode AUTO.LOITER (takeoff complete)" in rig.recorder.texts("mode")


def test_takeoff_default_altitude_is_mis_takeoff_alt_and_bad_altitude_refused():
    rig = Rig({"MIS_TAKEOFF_ALT": 4.0}).ready()
    refused = rig.cmd.request_takeoff_above_home(math.inf)
    assert not refused.ok and "not finite" in refused.reason, refused
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff().ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.run_s(3.0)
    assert abs(rig.altitude_m - 4.0) < 0.2, rig.altitude_m


def test_a_takeoff_altitude_set_just_before_the_request_is_the_one_flown():
    """MAVSDK's set_takeoff_altitude(5), arm(), takeoff() can all land in one poll of the MAVLink
    side, before the commander's next step: the echoed MIS_TAKEOFF_ALT must already apply."""
    store = ParamStore(all_param_defs())
    rig = Rig(params=store).ready()
    assert store.set("MIS_TAKEOFF_ALT", 5.0, persist=False).ok
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff().ok   # no commander step between
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.run_s(3.0)
    assert abs(rig.altitude_m - 5.0) < 0.2, f"took off to {rig.altitude_m:.2f} m, MIS_TAKEOFF_ALT 5 m"
    assert store.set("MIS_TAKEOFF_ALT", 7.0, persist=False).ok
    assert rig.cmd.config.mis_takeoff_alt == 7.0, rig.cmd.config.mis_takeoff_alt


def test_land_descends_lands_disarms_and_returns_to_hold():
    rig = Rig().ready()
    rig.cmd.request_arm()
    rig.cmd.request_takeoff_above_home(8.0)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    assert rig.cmd.request_land().ok
    rig.run_s(0.5)
    assert rig.cmd.landed_state == LANDED_STATE_LANDING
    rig.run_until(lambda: rig.cmd.landed, 30.0)
    assert rig.cmd.armed, "disarm must wait COM_DISARM_LAND after landing"
    rig.run_until(lambda: not rig.cmd.armed, 3.0)
    assert rig.cmd.mode_name == "AUTO.LOITER", "after an auto-disarm in Land, PX4 switches to Hold"
    assert rig.cmd.landed_state == LANDED_STATE_ON_GROUND
    assert "Disarmed (auto: landed)" in rig.recorder.texts("arming"), rig.recorder.texts()


def test_rtl_climbs_returns_descends_and_lands_at_home():
    rig = Rig({"RTL_RETURN_ALT": 15.0, "RTL_DESCEND_ALT": 8.0, "RTL_LAND_DELAY": 1.0}).ready()
    rig.cmd.request_arm()
    rig.cmd.request_takeoff_above_home(5.0)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.core.vehicle.pos_ned_m[:2] = (40.0, -30.0)      # as if flown 50 m away
    assert rig.cmd.request_mode(MAIN_POSCTL, 0).ok       # holds there
    rig.run_s(1.0)
    assert rig.cmd.request_rtl().ok and rig.nav.phase == "rtl_climb"
    rig.run_until(lambda: rig.nav.phase == "rtl_return", 15.0)
    assert abs(rig.altitude_m - 15.0) < 0.8, rig.altitude_m
    t_return = rig.run_until(lambda: rig.nav.phase != "rtl_return", 30.0)
    # 50 m at MPC_XY_CRUISE 5 m/s from rest to rest on the smoothed path: 10 s plus 2 x 1.2 s for
    # the jerk-limited start and stop (MPC_ACC_HOR 3, MPC_JERK_AUTO 4), plus PX4's early braking
    # and the tail into the point (measured 15 s with the vehicle on the path)
    assert 12.4 < t_return < 18.0, f"return took {t_return:.1f} s"
    rig.run_until(lambda: rig.nav.phase == "rtl_loiter", 20.0)
    assert abs(rig.altitude_m - 8.0) < 0.8, rig.altitude_m
    t_loiter = rig.run_until(lambda: rig.nav.phase == "rtl_land", 5.0)
    assert 0.9 < t_loiter < 1.1, f"RTL_LAND_DELAY 1 s, waited {t_loiter:.2f} s"
    rig.run_until(lambda: not rig.cmd.armed, 40.0)
    x, y, _ = rig.core.vehicle.pos_ned_m
    assert abs(x) < 0.5 and abs(y) < 0.5, f"landed {x:.2f}, {y:.2f} m from home"
    assert rig.cmd.mode_name == "AUTO.LOITER"


def test_rtl_near_home_does_not_climb():
    rig = Rig().ready()
    rig.cmd.request_arm()
    rig.cmd.request_takeoff_above_home(5.0)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    assert rig.cmd.request_rtl().ok
    rig.run_s(0.1)
    assert rig.nav.phase in ("rtl_return", "rtl_loiter", "rtl_land"), rig.nav.phase
    peak = rig.altitude_m
    while rig.cmd.armed and rig.t_us < 60e6:
        rig.step()
        peak = max(peak, rig.altitude_m)
    assert peak < 5.5, f"RTL within RTL_MIN_DIST climbed to {peak:.2f} m"
    assert not rig.cmd.armed


def test_takeoff_altitude_amsl_as_mav_cmd_nav_takeoff_param7():
    rig = Rig().ready()
    rig.cmd.request_arm()
    home_alt_m = rig.cmd.home.alt_m
    result = rig.cmd.request_takeoff(home_alt_m + 6.0)
    assert result.ok and result.reason == "takeoff to 6.0 m above home", result
    below = rig.cmd.request_takeoff(home_alt_m - 1.0)      # PX4: raised to home + MIS_TAKEOFF_ALT
    assert below.ok and below.reason == "takeoff to 2.5 m above home", below
    assert "Using minimum takeoff altitude: 2.50 m" in rig.recorder.texts("info"), rig.recorder.texts()


def test_reposition_refused_on_the_ground_then_flies_there_and_holds():
    import math

    from commander_fakes import HOME
    rig = Rig().ready()
    lat, lon, _ = HOME.to_geodetic((15.0, 0.0, 0.0))
    refused = rig.cmd.request_reposition(lat, lon, math.nan, 5.0)
    assert not refused.ok and refused.reason == "Reposition denied: not flying (take off first)", refused
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 15.0)
    result = rig.cmd.request_reposition(lat, lon, math.nan, 5.0)
    assert result.ok and rig.cmd.status.nav_phase == "reposition", (result, rig.cmd.status.nav_phase)
    assert any(t.startswith("Reposition to 47.") and len(t) <= 50 for t in rig.recorder.texts("mode")), \
        rig.recorder.texts()      # one STATUSTEXT (50 characters)
    rig.run_until(lambda: rig.cmd.status.nav_phase == "hold", 15.0)
    rig.run_s(3.0)
    pos = rig.core.vehicle.pos_ned_m
    assert abs(pos[0] - 15.0) < 0.3 and abs(pos[1]) < 0.3 and abs(rig.altitude_m - 5.0) < 0.3, pos
    bad = rig.cmd.request_reposition(math.nan, lon)
    assert not bad.ok and "not valid" in bad.reason, bad
