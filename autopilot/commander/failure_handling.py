"""The commander's failure reactions carried out: the position-loss failsafe (position_loss.py),
the failure detector's attitude and motor failures (failure_detector.py, motor_failure_detector.py),
the IMU loss, and flight termination, with PX4's choices (failure_reaction.py).

A mixin of Commander (state_machine.py), kept apart so the state machine stays its modes and
requests: it uses the commander's state (_core, _nav, _land, _fd, _motor_detector, _position_loss,
_imu_loss, _attitude_failed, _armed_at_us, _home, config, terminated) and its helpers (_emit,
_start_failsafe, _end_failsafe, _announce_and_respond, _set_mode, _pause, _disarm, request_mode).
"""
from __future__ import annotations

import math

from autopilot import events as ev
from autopilot.commander import position_loss
from autopilot.commander.failure_reaction import (
    DISARM_EARLY, TERMINATE, WARN_ONLY, attitude_failure_action, motor_failure_response,
)
from autopilot.commander.motor_failure_detector import MIN_HEIGHT_M as MOTOR_DETECTOR_MIN_HEIGHT_M
from autopilot.commander.params import CA_FAILURE_REMOVE_MOTOR
from autopilot.commander.px4_modes import MAIN_ALTCTL, MAIN_AUTO, MAIN_MANUAL, SUB_AUTO_LAND, SUB_AUTO_LOITER
from autopilot.navigator.descend import DESCEND

TERMINATION_FAILSAFE = "Flight termination"    # VehicleStatus.failsafe after a termination (it never clears)
MOTOR_FAILSAFE = "Motor failure"               # ... while the COM_ACT_FAIL_ACT action flies


class FailureReactions:
    """Commander methods: see the module docstring."""

    def _start_descend(self) -> None:
        """PX4 Descend (navigator/descend.py), reported as AUTO.LAND as PX4 reports it."""
        self._nav.start_descend(self._core.state.yaw_rad)
        self._set_mode(MAIN_AUTO, SUB_AUTO_LAND, " (Descend: no position)")

    def _check_position_loss(self, t_us: int, est) -> None:
        """No valid horizontal position in a position mode: Descend, or ALTCTL in POSCTL on the sticks
        (position_loss.py); back when the position is."""
        loss = self._position_loss
        if loss.active and not self._flying_position_fallback():
            loss.end()                           # the user chose a mode that can run (an attitude OFFBOARD)
        mode = None if (loss.active or self._nav.phase == DESCEND) else (self.main_mode, self.sub_mode)
        change = loss.update(t_us, est.flags, mode, self.armed, not self._land.landed, self.config.com_pos_fs_delay,
                             self._manual.present(t_us))
        self._end_failsafe((position_loss.FAILSAFE_NAME,), not loss.active)
        if change in (position_loss.DESCEND, position_loss.ALTITUDE):
            self._start_failsafe(position_loss.FAILSAFE_NAME)
            if change == position_loss.DESCEND:
                self._emit(ev.CRITICAL, position_loss.DESCEND_TEXT, "failsafe")
                self._start_descend()
            else:
                self._emit(ev.CRITICAL, position_loss.ALTITUDE_TEXT, "failsafe")
                self.request_mode(MAIN_ALTCTL, 0)
        elif change == position_loss.TERMINATE:
            self._terminate("no position and no altitude estimate")
        elif change == position_loss.REGAINED:
            self._emit(ev.INFO, position_loss.REGAINED_TEXT, "failsafe")
            intended = loss.intended_mode
            if intended in position_loss.RESUMED_MODES and intended != (MAIN_AUTO, SUB_AUTO_LOITER):
                self.request_mode(*intended)
            else:
                self._pause()

    def _flying_position_fallback(self) -> bool:
        """Whether the position-loss fallback (Descend or ALTCTL) still flies."""
        if self._position_loss.fallback == position_loss.ALTITUDE:
            return self.main_mode == MAIN_ALTCTL
        return self._nav.phase == DESCEND

    def _check_failure_detector(self, t_us: int, est) -> None:
        """Attitude and motor failures (failure_detector.py) and PX4's reactions (failure_reaction.py)."""
        cfg = self.config
        land = self._land
        height_m = self._home.pos_ned_m[2] - est.pos_ned_m[2] if self._home is not None else math.nan
        flying = self.armed and not (land.landed or land.ground_contact or land.maybe_landed)
        clear_of_ground = flying and height_m >= MOTOR_DETECTOR_MIN_HEIGHT_M     # NaN: False
        detected = self._motor_detector.update(t_us, est.omega_frd_rad_s, self._core.allocator.eta, clear_of_ground,
                                               cfg.fd_mot_res_thr, cfg.fd_mot_res_ttri)
        new_motors = self._fd.update_motors(self._reported_motor_mask, detected, cfg.fd_act_en == 1)
        if new_motors and self.armed and not self.terminated:
            self._on_motor_failure(new_motors)
        if self._imu_loss.lost(t_us, est.flags) and flying and not self.terminated:
            self._terminate("Gyro or accelerometer data lost")
            return
        failed = self._fd.update_attitude(t_us, self.armed and not land.landed, est.roll_rad, est.pitch_rad, cfg)
        if failed and not self._attitude_failed and not self.terminated:
            action = attitude_failure_action(t_us - self._armed_at_us, cfg.cbrk_flightterm)
            text = f"Attitude failure detected ({self._fd.describe()})"
            if action == TERMINATE:
                self._terminate(text)
            elif action == DISARM_EARLY:
                self._emit(ev.CRITICAL, f"{text} just after arming: disarming", "failsafe")
                self._disarm("failsafe: attitude failure")
            else:
                self._emit(ev.CRITICAL, f"Failsafe warning: {text}; termination blocked (CBRK_FLIGHTTERM)",
                           "failsafe")
        self._attitude_failed = failed

    def _on_motor_failure(self, new_mask: int) -> None:
        motors = [i for i in range(self._motor_detector.n_motors) if (self._fd.motor_failure_mask >> i) & 1]
        names = ", ".join(str(i + 1) for i in range(self._motor_detector.n_motors) if (new_mask >> i) & 1)
        self._emit(ev.CRITICAL, f"Motor failure detected: motor {names}", "failsafe")
        cfg = self.config
        if cfg.ca_failure_mode == CA_FAILURE_REMOVE_MOTOR:
            self._core.set_failed_motors(motors)
        if self._land.landed:
            return
        response = motor_failure_response(cfg.com_act_fail_act)
        if response == WARN_ONLY:
            return
        if response == TERMINATE:
            self._terminate(f"motor {names} failed")
            return
        self._start_failsafe(MOTOR_FAILSAFE)
        self._announce_and_respond(response, "motor failure")

    def _terminate(self, cause: str) -> None:
        """Flight termination: motors off from now on, the vehicle falls; it never clears (PX4
        framework.cpp); HEARTBEAT reports MAV_STATE_FLIGHT_TERMINATION (PX4 custom main mode MANUAL)."""
        self._emit(ev.CRITICAL, f"{cause}: {position_loss.TERMINATE_TEXT}", "failsafe")
        self.terminated = True
        self._start_failsafe(TERMINATION_FAILSAFE)
        self._nav.start_idle()
        self.main_mode, self.sub_mode = MAIN_MANUAL, 0
        self._emit(ev.EMERGENCY, "Flight termination active: motors off", "mode")
