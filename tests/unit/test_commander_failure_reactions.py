"""The commander's failure reactions end to end on the point-mass rig: position loss -> Descend and
back, attitude failure -> termination (or a warning behind CBRK_FLIGHTTERM), a reported motor
failure -> COM_ACT_FAIL_ACT with CA_FAILURE_MODE; each with its event (STATUSTEXT, Zenoh
autopilot/{i}/events) and HEARTBEAT system_status."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander import position_loss as pl
from autopilot.commander.px4_modes import MAIN_AUTO, MAIN_MANUAL, SUB_AUTO_LAND
from autopilot.events import CRITICAL
from autopilot.mavlink.vehicle_messages import system_status
from commander_fakes import Rig, healthy_flags

LOST = healthy_flags(position_xy_ok=False, position_ok=False)


def _hovering(overrides=None) -> Rig:
    rig = Rig({"COM_DISARM_LAND": 2.0, **(overrides or {})}).ready()
    assert rig.cmd.request_arm().ok
    assert rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    rig.run_s(5.0)                  # past PX4's early-takeoff window (spool-up + 3 s)
    return rig


def _critical_texts(rig) -> list[str]:
    return [e.text for e in rig.recorder.events if e.severity <= CRITICAL]


def test_position_loss_descends_reports_critical_and_refuses_position_modes():
    rig = _hovering({"COM_POS_FS_DELAY": 2})
    lost_at = rig.t_us
    rig.core.flags = LOST
    rig.run_until(lambda: rig.cmd.mode_name == "DESCEND", 5.0)
    delay_s = (rig.t_us - lost_at) / 1e6
    assert 2.0 <= delay_s <= 2.04, f"Descend {delay_s:.3f} s after the loss, want COM_POS_FS_DELAY 2 s"
    assert pl.DESCEND_TEXT in _critical_texts(rig), _critical_texts(rig)
    st = rig.cmd.status
    assert (st.main_mode, st.sub_mode) == (MAIN_AUTO, SUB_AUTO_LAND), "PX4 reports Descend as AUTO.LAND"
    assert st.failsafe == pl.FAILSAFE_NAME and system_status(st) == mavlink.MAV_STATE_CRITICAL
    refused = rig.cmd.request_hold()
    assert not refused.ok and "no valid position" in refused.reason, refused
    z0 = rig.core.vehicle.pos_ned_m[2]
    rig.run_s(2.0)
    sink_m_s = (rig.core.vehicle.pos_ned_m[2] - z0) / 2.0
    assert 0.5 <= sink_m_s <= 0.75, f"descending at {sink_m_s:.2f} m/s, want MPC_LAND_SPEED 0.7"


def test_position_regained_ends_descend_and_holds():
    rig = _hovering()
    rig.core.flags = LOST
    rig.run_until(lambda: rig.cmd.mode_name == "DESCEND", 5.0)
    rig.core.flags = healthy_flags()
    rig.run_s(0.1)
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.status.failsafe is None, rig.recorder.texts()
    assert pl.REGAINED_TEXT in rig.recorder.texts("failsafe")
    assert system_status(rig.cmd.status) == mavlink.MAV_STATE_ACTIVE


def test_descend_lands_and_disarms():
    rig = _hovering()
    rig.core.flags = LOST
    rig.run_until(lambda: not rig.cmd.armed, 30.0)
    assert "Disarmed (auto: landed)" in rig.recorder.texts("arming"), rig.recorder.texts()


def test_attitude_failure_terminates_when_cbrk_flightterm_allows():
    rig = _hovering({"CBRK_FLIGHTTERM": 0})
    tilted_at = rig.t_us
    rig.core.vehicle.roll_rad = math.radians(75.0)
    rig.run_until(lambda: rig.cmd.terminated, 2.0)
    delay_s = (rig.t_us - tilted_at) / 1e6
    assert 0.3 <= delay_s <= 0.34, f"terminated {delay_s:.3f} s after the tilt, want FD_FAIL_R_TTRI 0.3 s"
    st = rig.cmd.status
    assert not rig.cmd.outputs_enabled and rig.cmd.armed, "termination cuts the motors, the vehicle stays armed"
    assert system_status(st) == mavlink.MAV_STATE_FLIGHT_TERMINATION and st.main_mode == MAIN_MANUAL
    assert any("switching to Terminate" in t for t in _critical_texts(rig)), _critical_texts(rig)
    assert not rig.cmd.request_hold().ok and not rig.cmd.request_land().ok, "termination never clears"


def test_attitude_failure_only_warns_behind_the_circuit_breaker():
    rig = _hovering()                                    # CBRK_FLIGHTTERM 121212: PX4's default
    rig.core.vehicle.roll_rad = math.radians(75.0)
    rig.run_s(1.0)
    assert not rig.cmd.terminated and rig.cmd.outputs_enabled
    assert any("termination blocked (CBRK_FLIGHTTERM)" in t for t in _critical_texts(rig)), _critical_texts(rig)


def test_reported_motor_failure_lands_and_removes_the_motor():
    rig = _hovering({"COM_ACT_FAIL_ACT": 2, "CA_FAILURE_MODE": 1})
    rig.cmd.note_motor_failures(0b0100)
    rig.run_s(0.05)
    st = rig.cmd.status
    assert "Motor failure detected: motor 3" in _critical_texts(rig), _critical_texts(rig)
    assert st.mode_name == "AUTO.LAND" and st.failsafe == "Motor failure", st
    assert system_status(st) == mavlink.MAV_STATE_CRITICAL and st.motor_failure_mask == 0b0100
    assert rig.core.failed_motors == (2,), rig.core.failed_motors


def test_motor_failure_warning_only_by_default():
    rig = _hovering()
    rig.cmd.note_motor_failures(0b0001)
    rig.run_s(0.05)
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.core.failed_motors == ()
    assert "Motor failure detected: motor 1" in _critical_texts(rig)


def test_motor_failure_terminate_action():
    rig = _hovering({"COM_ACT_FAIL_ACT": 4})
    rig.cmd.note_motor_failures(0b0010)
    rig.run_s(0.05)
    assert rig.cmd.terminated and system_status(rig.cmd.status) == mavlink.MAV_STATE_FLIGHT_TERMINATION
