"""The manual modes in the commander (autopilot/commander/manual_mode.py) on the kinematic vehicle:
when ALTCTL / STABILIZED / MANUAL / ACRO may be entered and armed in (PX4: armed only with sticks,
disarmed always; the throttle rules of Commander::arm), POSCTL flying the sticks once they come, the
loss of the signal after COM_RC_LOSS_T on both clocks and each NAV_RCL_ACT response, the way back,
COM_RCL_EXCEPT, COM_RC_IN_MODE's sources, and the stick override (COM_RC_OVERRIDE)."""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander import manual_mode as mm
from autopilot.commander.manual_signal import ManualControlSignal, ManualSticks
from autopilot.commander.px4_modes import (
    MAIN_ACRO, MAIN_ALTCTL, MAIN_AUTO, MAIN_MANUAL, MAIN_POSCTL, MAIN_STABILIZED, SUB_AUTO_LOITER,
)
from autopilot.commander.state_machine import MANUAL_CONTROL_FAILSAFE, UPDATE_PERIOD_US
from autopilot.commander.status import MANUAL_SIGNAL_DISABLED, MANUAL_SIGNAL_MISSING, MANUAL_SIGNAL_PRESENT
from autopilot.navigator.manual import PHASES, POSITION
from autopilot.params.definitions import all_param_defs
from autopilot.params.store import ParamStore
from autopilot.mavlink.vehicle_messages import system_status
from commander_fakes import Rig
from contract.hil_timing import SENSOR_PERIOD_US

JOY_PERIOD_US = 40_000                      # a joystick at 25 Hz
CENTRE = ManualSticks()
LOW = ManualSticks(throttle=-1.0)
SOURCE = ("gcs", 255, 190)
LOSS_BOUND_S = 0.5 + UPDATE_PERIOD_US * 1e-6 + SENSOR_PERIOD_US * 1e-6


def rig_with(overrides=None) -> Rig:
    """A Rig on the whole parameter table (the manual parameters included) with overrides."""
    return Rig(params=ParamStore(all_param_defs(), None, overrides or {})).ready()


def fly(rig: Rig, sticks: ManualSticks, seconds: float, source=SOURCE, until=None) -> None:
    """`seconds` of sim time (or until until() is true) with `sticks` arriving every JOY_PERIOD_US."""
    for _ in range(int(round(seconds * 1e6 / SENSOR_PERIOD_US))):
        if until is not None and until():
            return
        if rig.t_us % JOY_PERIOD_US == 0:
            rig.cmd.note_manual_control(sticks, rig.t_us, source)
        rig.step()


def posctl_in_the_air(overrides=None) -> Rig:
    """Armed in POSCTL with sticks, 5 m up on the throttle, then centred."""
    rig = rig_with(overrides)
    fly(rig, LOW, 0.2)
    assert rig.cmd.request_mode(MAIN_POSCTL).ok
    assert rig.cmd.request_arm().ok, rig.recorder.texts()
    fly(rig, ManualSticks(throttle=0.8), 4.0)
    fly(rig, CENTRE, 2.0)
    assert rig.altitude_m > 3.0 and not rig.cmd.landed, (rig.altitude_m, rig.recorder.texts()[-5:])
    assert rig.nav.phase == PHASES[POSITION]
    return rig


def last_sample_us(rig: Rig) -> int:
    return rig.t_us - rig.t_us % JOY_PERIOD_US


@pytest.mark.parametrize("main, name", [(MAIN_ALTCTL, "ALTCTL"), (MAIN_STABILIZED, "STABILIZED"),
                                        (MAIN_MANUAL, "MANUAL"), (MAIN_ACRO, "ACRO")])
def test_disarmed_the_switch_is_accepted_without_sticks_and_arming_then_needs_them(main, name):
    rig = Rig().ready()
    result = rig.cmd.request_mode(main)
    assert result.ok and rig.cmd.mode_name == name, result
    result = rig.cmd.request_arm()
    assert not result.ok and result.reason == f"Arming denied: {mm.NO_MANUAL_INPUT}", result
    fly(rig, LOW, 0.1)
    assert rig.cmd.request_arm().ok, rig.recorder.texts()


def test_armed_the_switch_needs_sticks_and_is_a_temporary_refusal_in_px4_words():
    rig = Rig().ready()
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    result = rig.cmd.request_mode(MAIN_ALTCTL)
    text = "Switching to Altitude is currently not available: No manual control input"
    assert not result.ok and result.temporary and result.reason == text, result
    assert text in rig.recorder.texts("refusal") and rig.cmd.mode_name == "AUTO.LOITER"
    fly(rig, CENTRE, 0.1)
    assert rig.cmd.request_mode(MAIN_ALTCTL).ok and rig.cmd.mode_name == "ALTCTL"


@pytest.mark.parametrize("main, sticks, refusal", [
    (MAIN_POSCTL, ManualSticks(throttle=0.5), "Arming denied: throttle above center"),
    (MAIN_ALTCTL, ManualSticks(throttle=0.21), "Arming denied: throttle above center"),
    (MAIN_STABILIZED, CENTRE, "Arming denied: high throttle"),
    (MAIN_ACRO, ManualSticks(throttle=-0.8), "Arming denied: high throttle"),
    (MAIN_POSCTL, ManualSticks(throttle=0.2), None),          # PX4: above centre is > 0.2
    (MAIN_STABILIZED, ManualSticks(throttle=-0.81), None),    # PX4: low is < -0.8
])
def test_arming_follows_px4s_throttle_rules(main, sticks, refusal):
    rig = Rig().ready()
    fly(rig, sticks, 0.1)
    assert rig.cmd.request_mode(main).ok
    result = rig.cmd.request_arm()
    assert (result.ok, result.reason) == ((True, "armed") if refusal is None else (False, refusal)), result


def test_posctl_without_sticks_holds_and_flies_them_from_the_first_sample():
    rig = Rig().ready()
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    assert rig.cmd.request_mode(MAIN_POSCTL).ok and rig.nav.phase == "hold"
    rig.run_s(1.0)
    fly(rig, ManualSticks(pitch=0.5), 3.0)
    assert rig.nav.phase == PHASES[POSITION]
    assert rig.core.vehicle.vel_ned_m_s[0] > 1.0, f"half pitch stick flies north: {rig.core.vehicle.vel_ned_m_s}"


def test_loss_runs_nav_rcl_act_return_within_com_rc_loss_t_and_one_commander_period():
    rig = posctl_in_the_air()
    last = last_sample_us(rig)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.RTL", 2.0)
    reaction_s = (rig.t_us - last) * 1e-6
    assert 0.5 <= reaction_s <= LOSS_BOUND_S, f"loss -> Return {reaction_s:.3f} s after the last sample"
    assert "Failsafe: manual control lost, returning" in rig.recorder.texts("failsafe")
    assert rig.cmd.status.failsafe == MANUAL_CONTROL_FAILSAFE
    assert system_status(rig.cmd.status) == mavlink.MAV_STATE_CRITICAL, "HEARTBEAT during the failsafe"
    fly(rig, CENTRE, 0.1)                                     # regained: Return goes on (PX4), failsafe cleared
    assert "Manual control regained" in rig.recorder.texts("failsafe")
    assert rig.cmd.mode_name == "AUTO.RTL" and rig.cmd.status.failsafe is None
    assert system_status(rig.cmd.status) == mavlink.MAV_STATE_ACTIVE


def test_a_hold_the_loss_started_hands_back_to_the_mode_before_when_the_sticks_return():
    rig = posctl_in_the_air({"NAV_RCL_ACT": 1})
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 2.0)
    assert "Failsafe: manual control lost, holding" in rig.recorder.texts("failsafe")
    fly(rig, CENTRE, 0.1)
    assert rig.cmd.mode_name == "POSCTL" and rig.cmd.status.failsafe is None, rig.recorder.texts()[-4:]
    assert rig.nav.phase == PHASES[POSITION]


def test_nav_rcl_act_0_reports_only_unless_the_mode_needs_the_sticks():
    rig = posctl_in_the_air({"NAV_RCL_ACT": 0})
    rig.run_s(1.0)
    assert rig.cmd.mode_name == "POSCTL" and "Manual control lost (NAV_RCL_ACT 0: no action)" in rig.recorder.texts()
    fly(rig, CENTRE, 0.2)
    assert rig.cmd.request_mode(MAIN_ALTCTL).ok
    rig.run_s(1.0)
    assert rig.cmd.mode_name == "AUTO.LOITER", rig.recorder.texts()[-4:]


def test_armed_without_sticks_their_absence_is_no_loss_until_they_once_came():
    rig = Rig().ready()
    assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.run_s(2.0)
    assert not any("Manual control lost" in t for t in rig.recorder.texts())
    fly(rig, CENTRE, 0.5)                                     # a joystick joins in flight, then stops
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.RTL", 2.0)


def test_com_rcl_except_hold_ignores_the_loss_in_hold():
    rig = posctl_in_the_air({"COM_RCL_EXCEPT": 2})
    assert rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_LOITER).ok
    rig.run_s(2.0)
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.status.failsafe is None
    assert rig.cmd.request_mode(MAIN_POSCTL).ok                # out of the exception: the loss counts now
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.RTL", 1.0)


def test_loss_on_the_ground_takes_no_action():
    rig = Rig().ready()
    fly(rig, LOW, 0.2)
    assert rig.cmd.request_mode(MAIN_POSCTL).ok and rig.cmd.request_arm().ok
    rig.run_s(1.0)
    assert rig.cmd.armed and rig.cmd.mode_name == "POSCTL"
    assert "Manual control lost (on the ground: no action)" in rig.recorder.texts("failsafe")


def test_a_live_joystick_on_the_wall_clock_is_never_lost_faster_than_real_time_a_stopped_one_is():
    rig = posctl_in_the_air()
    rig.wall_per_sim_s = 1.0 / 30.0                           # --speed 0 at 30x: a 25 Hz joystick is 1.2 sim s apart
    for _ in range(10):
        rig.cmd.note_manual_control(CENTRE, rig.t_us, SOURCE)
        wall0 = rig.wall_s
        rig.run_s(1.2)
    assert rig.cmd.mode_name == "POSCTL", rig.recorder.texts()[-3:]
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.RTL", 30.0)
    assert 0.5 <= rig.wall_s - wall0 <= 0.5 + 2 * UPDATE_PERIOD_US * 1e-6 / 30.0 + 0.05, rig.wall_s - wall0


def test_com_rc_in_mode_3_keeps_the_first_source_until_it_times_out():
    rig = Rig().ready()
    other = ("api", 42, 1)
    assert rig.cmd.note_manual_control(CENTRE, rig.t_us, SOURCE)
    assert not rig.cmd.note_manual_control(LOW, rig.t_us, other)
    rig.run_s(0.6)
    assert rig.cmd.note_manual_control(LOW, rig.t_us, other), "the first source timed out"


@pytest.mark.parametrize("mode, taken", [(0, False), (1, True), (2, True), (4, False)])
def test_com_rc_in_mode_decides_what_is_taken(mode, taken):
    rig = rig_with({"COM_RC_IN_MODE": mode})
    assert rig.cmd.note_manual_control(CENTRE, rig.t_us, SOURCE) is taken
    if mode == 2:
        assert rig.cmd.note_manual_control(LOW, rig.t_us, ("api", 42, 1)), "mode 2: the latest source wins"


def test_status_reports_the_signal_missing_present_then_missing_again_and_disabled_with_com_rc_in_mode_4():
    rig = rig_with()
    assert rig.cmd.status.manual_signal == MANUAL_SIGNAL_MISSING, "no sticks yet"
    fly(rig, CENTRE, 0.2)
    assert rig.cmd.status.manual_signal == MANUAL_SIGNAL_PRESENT
    rig.run_s(0.5 + 2 * UPDATE_PERIOD_US * 1e-6)           # past COM_RC_LOSS_T on both clocks (the rig's are one)
    assert rig.cmd.status.manual_signal == MANUAL_SIGNAL_MISSING, "stopped: missing again"
    assert rig_with({"COM_RC_IN_MODE": 4}).cmd.status.manual_signal == MANUAL_SIGNAL_DISABLED


def test_sticks_in_hold_take_over_only_past_com_rc_stick_ov_and_not_with_com_rc_override_0():
    for override, expected in ((1, "POSCTL"), (0, "AUTO.LOITER")):
        rig = rig_with({"COM_RC_OVERRIDE": override})
        fly(rig, CENTRE, 0.1)
        assert rig.cmd.request_arm().ok and rig.cmd.request_takeoff_above_home(5.0).ok
        fly(rig, CENTRE, 20.0, until=lambda: rig.cmd.mode_name == "AUTO.LOITER")
        assert rig.cmd.mode_name == "AUTO.LOITER", rig.recorder.texts()[-3:]
        fly(rig, ManualSticks(yaw=0.29), 1.0)
        assert rig.cmd.mode_name == "AUTO.LOITER", "29 % is below COM_RC_STICK_OV 30 %"
        fly(rig, ManualSticks(yaw=0.31), 0.2)
        assert rig.cmd.mode_name == expected, (override, rig.recorder.texts()[-3:])
        assert (mm.TAKEOVER in rig.recorder.texts("mode")) == (expected == "POSCTL")


def test_bad_sticks_are_refused_with_a_clear_error_and_change_nothing():
    for kwargs in ({"pitch": 1.5}, {"throttle": float("nan")}, {"yaw": float("inf")}, {"roll": "0"}):
        with pytest.raises(ValueError, match=next(iter(kwargs))):
            ManualSticks(**kwargs)
    signal = ManualControlSignal(lambda: 0.0)
    with pytest.raises(TypeError):
        signal.note((0, 0, 0, 0), 0, SOURCE, 0.5, True)
    assert signal.latest is None and signal.received_us == -1


def test_position_loss_in_posctl_on_the_sticks_falls_back_to_altctl_and_back():
    """PX4 checkModeFallback: POSCTL that cannot run (no position) -> ALTCTL while the sticks are there;
    POSCTL again when the position returns (commander/position_loss.py)."""
    from autopilot.commander import position_loss as pl
    from commander_fakes import healthy_flags
    rig = posctl_in_the_air()
    lost_at = rig.t_us
    rig.core.flags = healthy_flags(position_xy_ok=False, position_ok=False)
    fly(rig, CENTRE, 2.0, until=lambda: rig.cmd.main_mode == MAIN_ALTCTL)
    delay_s = (rig.t_us - lost_at) / 1e6
    assert rig.cmd.main_mode == MAIN_ALTCTL and 1.0 <= delay_s <= 1.04, (delay_s, rig.recorder.texts()[-4:])
    assert pl.ALTITUDE_TEXT in rig.recorder.texts("failsafe") and rig.cmd.status.failsafe == pl.FAILSAFE_NAME
    rig.core.flags = healthy_flags()
    fly(rig, CENTRE, 0.1)
    assert rig.cmd.main_mode == MAIN_POSCTL and rig.cmd.status.failsafe is None, rig.recorder.texts()[-4:]
