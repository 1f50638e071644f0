"""OFFBOARD in the commander (autopilot/commander/offboard_mode.py) on the kinematic vehicle: when the
switch is accepted (PX4: armed only with a setpoint stream; disarmed always, arming then needs
it), the loss of the stream after COM_OF_LOSS_T and each COM_OBL_RC_ACT response (with and without
the sticks: PX4's fallback chain, commander/offboard_loss.py), the return to
OFFBOARD when the stream comes back, and the user's mode change that ends the fallback."""
from __future__ import annotations

import math

import pytest

from autopilot.commander.manual_signal import ManualSticks
from autopilot.commander.offboard_mode import NO_SIGNAL, SWITCH_REFUSED, OffboardMode
from autopilot.commander.offboard_signal import OffboardSetpoint
from autopilot.commander.px4_modes import MAIN_AUTO, MAIN_OFFBOARD, SUB_AUTO_LOITER
from autopilot.commander.state_machine import OFFBOARD_FAILSAFE, UPDATE_PERIOD_US
from commander_fakes import Rig, healthy_flags
from contract.hil_timing import SENSOR_PERIOD_US

STREAM_PERIOD_US = 50_000                    # a companion at 20 Hz (MAVSDK's offboard rate)
JOYSTICK_PERIOD_US = 40_000                  # QGroundControl's joystick rate, 25 Hz
ABOVE_5_M = OffboardSetpoint(pos_ned_m=(0.0, 0.0, -5.0), yaw_rad=0.0)
COMMANDER_PERIOD_S = UPDATE_PERIOD_US * 1e-6
SENSOR_PERIOD_S = SENSOR_PERIOD_US * 1e-6      # the rig sees a response after the sensor step it came in


def stream(rig: Rig, setpoint: OffboardSetpoint, seconds: float) -> None:
    """Fly `seconds` of sim time with `setpoint` arriving every STREAM_PERIOD_US."""
    for _ in range(int(round(seconds * 1e6 / SENSOR_PERIOD_US))):
        if rig.t_us % STREAM_PERIOD_US == 0:
            rig.cmd.note_offboard_setpoint(setpoint, rig.t_us)
        rig.step()


def in_offboard_at_5_m(overrides=None) -> Rig:
    rig = Rig(overrides).ready()
    stream(rig, ABOVE_5_M, 0.2)
    assert rig.cmd.request_mode(MAIN_OFFBOARD).ok
    assert rig.cmd.request_arm().ok, rig.recorder.texts()
    stream(rig, ABOVE_5_M, 12.0)
    assert abs(rig.altitude_m - 5.0) < 0.1, f"offboard position setpoint 5 m up: at {rig.altitude_m:.2f} m"
    assert rig.cmd.mode_name == "OFFBOARD" and not rig.cmd.landed
    return rig


def loss_reaction_s(rig: Rig, mode_or_disarmed: str) -> float:
    """Stop the stream; sim seconds from the last setpoint until the response shows."""
    last_us = rig.t_us - rig.t_us % STREAM_PERIOD_US    # the last setpoint's arrival (stream() noted it then)
    rig.run_until(lambda: (not rig.cmd.armed) if mode_or_disarmed == "disarmed" else rig.cmd.mode_name == mode_or_disarmed,
                  5.0)
    return (rig.t_us - last_us) * 1e-6


def test_disarmed_the_switch_is_accepted_without_a_stream_and_arming_then_needs_one():
    rig = Rig().ready()
    result = rig.cmd.request_mode(MAIN_OFFBOARD)
    assert result.ok and rig.cmd.mode_name == "OFFBOARD", result
    result = rig.cmd.request_arm()
    assert not result.ok and result.reason == f"Arming denied: {NO_SIGNAL}", result
    assert result.reason in rig.recorder.texts("refusal")
    stream(rig, ABOVE_5_M, 0.1)
    assert rig.cmd.request_arm().ok, rig.recorder.texts()


def test_armed_the_switch_needs_a_recent_stream_and_is_a_temporary_refusal():
    rig = Rig().ready()
    assert rig.cmd.request_arm().ok
    result = rig.cmd.request_mode(MAIN_OFFBOARD)
    assert not result.ok and result.temporary, result
    assert result.reason == f"{SWITCH_REFUSED}: {NO_SIGNAL}" and result.reason in rig.recorder.texts("refusal")
    assert rig.cmd.mode_name == "AUTO.LOITER"
    stream(rig, ABOVE_5_M, 0.2)
    rig.run_s(1.0 + 2 * COMMANDER_PERIOD_S)           # now older than COM_OF_LOSS_T (1 s)
    assert not rig.cmd.request_mode(MAIN_OFFBOARD).ok, "a stale stream is no stream"
    stream(rig, ABOVE_5_M, 0.2)
    assert rig.cmd.request_mode(MAIN_OFFBOARD).ok and rig.cmd.mode_name == "OFFBOARD"


def test_a_position_setpoint_needs_a_position_estimate_an_attitude_setpoint_does_not():
    rig = Rig().ready()
    assert rig.cmd.request_arm().ok
    rig.core.flags = healthy_flags(position_ok=False)
    stream(rig, ABOVE_5_M, 0.2)
    assert not rig.cmd.request_mode(MAIN_OFFBOARD).ok
    level = OffboardSetpoint(q_ned_frd=(1.0, 0.0, 0.0, 0.0), thrust=0.2)
    stream(rig, level, 0.2)
    assert rig.cmd.request_mode(MAIN_OFFBOARD).ok, rig.recorder.texts()[-3:]
    rig.core.flags = healthy_flags(attitude_ok=False)
    stream(rig, level, 0.1)
    assert rig.cmd.mode_name != "OFFBOARD", "no attitude estimate: OFFBOARD cannot run (PX4 mode requirement)"


@pytest.mark.parametrize("action, fallback", [
    (0, "AUTO.LOITER"), (1, "AUTO.LOITER"), (2, "AUTO.LOITER"), (3, "AUTO.RTL"), (4, "AUTO.LAND"), (5, "AUTO.LOITER"),
    (6, "disarmed"), (7, "disarmed"),
])
def test_stream_loss_runs_com_obl_rc_act_within_the_timeout_and_one_commander_period(action, fallback):
    rig = in_offboard_at_5_m({"COM_OBL_RC_ACT": action})
    reaction_s = loss_reaction_s(rig, fallback)
    assert 1.0 <= reaction_s <= 1.0 + COMMANDER_PERIOD_S + SENSOR_PERIOD_S, \
        f"COM_OBL_RC_ACT {action} -> {fallback} {reaction_s:.3f} s after the last setpoint (COM_OF_LOSS_T 1 s)"
    failsafe = [t for t in rig.recorder.texts("failsafe") if t.startswith("Failsafe: offboard signal lost, ")]
    assert len(failsafe) == 1, rig.recorder.texts()
    if fallback != "disarmed":
        assert rig.cmd.status.failsafe == OFFBOARD_FAILSAFE and rig.cmd.armed


def stream_with_sticks(rig: Rig, setpoint: OffboardSetpoint | None, seconds: float) -> None:
    """As stream(), with centred sticks arriving every JOYSTICK_PERIOD_US too (None: no setpoints)."""
    for _ in range(int(round(seconds * 1e6 / SENSOR_PERIOD_US))):
        if setpoint is not None and rig.t_us % STREAM_PERIOD_US == 0:
            rig.cmd.note_offboard_setpoint(setpoint, rig.t_us)
        if rig.t_us % JOYSTICK_PERIOD_US == 0:
            assert rig.cmd.note_manual_control(ManualSticks(), rig.t_us, ("test", 255, 190))
        rig.step()


@pytest.mark.parametrize("action, fallback", [(0, "POSCTL"), (1, "ALTCTL"), (2, "STABILIZED")])
def test_with_the_sticks_present_position_altitude_and_manual_fly_their_manual_mode(action, fallback):
    # PX4 failsafe.cpp fromOffboardLossActParam: FallbackPosCtrl / AltCtrl / Stab, each able to run with
    # manual control input (offboard_loss.py); without it the chain ends in Hold (the test above)
    rig = Rig({"COM_OBL_RC_ACT": action}).ready()
    stream_with_sticks(rig, ABOVE_5_M, 0.2)
    assert rig.cmd.request_mode(MAIN_OFFBOARD).ok
    assert rig.cmd.request_arm().ok, rig.recorder.texts()
    stream_with_sticks(rig, ABOVE_5_M, 12.0)
    assert rig.cmd.mode_name == "OFFBOARD" and abs(rig.altitude_m - 5.0) < 0.1, rig.recorder.texts()[-3:]
    last_us = rig.t_us - rig.t_us % STREAM_PERIOD_US
    t0 = rig.t_us
    while rig.cmd.mode_name != fallback and rig.t_us - t0 < 5_000_000:
        stream_with_sticks(rig, None, SENSOR_PERIOD_S)
    reaction_s = (rig.t_us - last_us) * 1e-6
    assert rig.cmd.mode_name == fallback, f"COM_OBL_RC_ACT {action}: {rig.cmd.mode_name}, {rig.recorder.texts()[-3:]}"
    assert 1.0 <= reaction_s <= 1.0 + COMMANDER_PERIOD_S + SENSOR_PERIOD_S, reaction_s
    assert f"Failsafe: offboard signal lost, switching to {fallback}" in rig.recorder.texts("failsafe")
    assert rig.cmd.status.failsafe == OFFBOARD_FAILSAFE and rig.cmd.armed
    stream_with_sticks(rig, None, 2.0)
    assert rig.cmd.mode_name == fallback and abs(rig.altitude_m - 5.0) < 0.5, \
        f"{fallback} on centred sticks at {rig.altitude_m:.2f} m: {rig.recorder.texts()[-3:]}"


def test_com_of_loss_t_sets_the_timeout():
    rig = in_offboard_at_5_m({"COM_OF_LOSS_T": 3.0, "COM_OBL_RC_ACT": 5})
    reaction_s = loss_reaction_s(rig, "AUTO.LOITER")
    assert 3.0 <= reaction_s <= 3.0 + COMMANDER_PERIOD_S + SENSOR_PERIOD_S, reaction_s


def test_the_stream_coming_back_returns_to_offboard_and_clears_the_failsafe():
    rig = in_offboard_at_5_m()
    loss_reaction_s(rig, "AUTO.LOITER")
    rig.run_s(1.0)
    stream(rig, OffboardSetpoint(pos_ned_m=(3.0, 0.0, -5.0), yaw_rad=0.0), 0.1)
    assert rig.cmd.mode_name == "OFFBOARD" and rig.cmd.status.failsafe is None, rig.recorder.texts()[-3:]
    assert "Mode OFFBOARD (offboard signal regained)" in rig.recorder.texts("mode")
    stream(rig, OffboardSetpoint(pos_ned_m=(3.0, 0.0, -5.0), yaw_rad=0.0), 8.0)
    assert abs(rig.core.vehicle.pos_ned_m[0] - 3.0) < 0.1, rig.core.vehicle.pos_ned_m


def test_a_mode_change_during_the_fallback_ends_it():
    rig = in_offboard_at_5_m({"COM_OBL_RC_ACT": 3})
    loss_reaction_s(rig, "AUTO.RTL")
    assert rig.cmd.request_mode(MAIN_AUTO, SUB_AUTO_LOITER).ok
    rig.run_s(COMMANDER_PERIOD_S)                   # the next commander step sees the fallback ended
    assert rig.cmd.status.failsafe is None
    stream(rig, ABOVE_5_M, 0.5)
    assert rig.cmd.mode_name == "AUTO.LOITER", "the user chose Hold: the stream does not take the vehicle back"


def test_loss_on_the_ground_does_not_return_and_disarmed_nothing_happens():
    rig = Rig({"COM_OBL_RC_ACT": 3}).ready()
    on_ground = OffboardSetpoint(pos_ned_m=(0.0, 0.0, 0.0), yaw_rad=0.0)
    stream(rig, on_ground, 0.2)
    assert rig.cmd.request_mode(MAIN_OFFBOARD).ok and rig.cmd.request_arm().ok
    stream(rig, on_ground, 1.0)
    assert rig.cmd.setpoint.idle, "landed, a setpoint at ground level: motors at idle (PX4 offboard takeoff logic)"
    loss_reaction_s(rig, "AUTO.LOITER")                 # PX4's RTL does not take off from the ground
    assert rig.cmd.landed
    idle = Rig().ready()
    assert idle.cmd.request_mode(MAIN_OFFBOARD).ok
    idle.run_s(3.0)
    assert idle.cmd.mode_name == "OFFBOARD" and not idle.recorder.texts("failsafe")


def test_velocity_stream_is_lost_when_the_velocity_estimate_is():
    rig = in_offboard_at_5_m({"COM_OBL_RC_ACT": 4})
    stop = OffboardSetpoint(vel_ned_m_s=(0.0, 0.0, 0.0), yaw_rad=0.0)
    stream(rig, stop, 0.5)
    rig.core.flags = healthy_flags(velocity_ok=False)
    stream(rig, stop, 2 * COMMANDER_PERIOD_S)
    assert rig.cmd.mode_name == "AUTO.LAND", (rig.cmd.mode_name, rig.recorder.texts()[-3:])


def test_offboard_flies_velocity_and_stops_on_an_unpaired_setpoint():
    rig = in_offboard_at_5_m()
    stream(rig, OffboardSetpoint(vel_ned_m_s=(1.0, 0.0, 0.0), yaw_rad=0.0), 3.0)
    assert rig.core.vehicle.vel_ned_m_s[0] == pytest.approx(1.0, abs=0.05), rig.core.vehicle.vel_ned_m_s
    unpaired = OffboardSetpoint(pos_ned_m=(2.0, math.nan, -5.0))      # north without east: PX4 stops
    stream(rig, unpaired, 2.0)
    assert abs(rig.core.vehicle.vel_ned_m_s[0]) < 0.05 and rig.cmd.mode_name == "OFFBOARD", rig.core.vehicle.vel_ned_m_s


@pytest.mark.parametrize("kwargs, field", [
    (dict(pos_ned_m=(1.0, 2.0)), "pos_ned_m"),
    (dict(vel_ned_m_s=(math.inf, 0.0, 0.0)), "vel_ned_m_s"),
    (dict(q_ned_frd=(1.0, 0.0, 0.0, math.nan), thrust=0.5), "q_ned_frd"),
    (dict(q_ned_frd=(0.5, 0.0, 0.0, 0.0), thrust=0.5), "unit quaternion"),
    (dict(rate_frd_rad_s=(0.0, 0.0, 0.0)), "thrust"),
    (dict(pos_ned_m=(0.0, 0.0, -1.0), yaw_rad=math.inf), "yaw_rad"),
])
def test_an_offboard_setpoint_refuses_what_the_flight_core_cannot_fly(kwargs, field):
    with pytest.raises(ValueError, match=field):
        OffboardSetpoint(**kwargs)


def test_the_signal_takes_only_setpoints_that_set_something():
    rig = Rig()
    with pytest.raises(ValueError, match="must set"):
        rig.cmd.note_offboard_setpoint(OffboardSetpoint(yaw_rad=1.0), 0)


class _UnreadFlags:
    """Estimator flags that fail when read."""

    def __getattr__(self, name):
        raise AssertionError(f"flags.{name} read")


def test_outside_offboard_without_a_fallback_the_stream_is_not_judged():
    mode = OffboardMode()
    mode.signal.note(ABOVE_5_M, 0)
    assert mode.update(SENSOR_PERIOD_US, 1.0, _UnreadFlags(), (MAIN_AUTO, SUB_AUTO_LOITER), armed=True) is None
    mode.fell_back_to((MAIN_AUTO, SUB_AUTO_LOITER))
    with pytest.raises(AssertionError, match="flags.attitude_ok read"):
        mode.update(SENSOR_PERIOD_US, 1.0, _UnreadFlags(), (MAIN_AUTO, SUB_AUTO_LOITER), armed=True)
    assert ABOVE_5_M.controls is ABOVE_5_M.controls, "computed once for a frozen setpoint"
