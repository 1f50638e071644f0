"""The failure detector (PX4 src/modules/commander/failure_detector/FailureDetector.cpp): attitude
failure and motor failure, as flags the commander's failsafes act on.

- Attitude: |roll| beyond FD_FAIL_R (deg) for FD_FAIL_R_TTRI seconds, or |pitch| beyond FD_FAIL_P
  for FD_FAIL_P_TTRI, from the estimated attitude's Euler angles (PX4 updateAttitudeStatus; a limit
  of 0 disables the axis). PX4's hysteresis: the flag rises after the trigger time of continuous
  excess and falls at once. Checked only while armed (PX4: while attitude control runs), so a
  vehicle tipped on the ground after a crash does not count.
- Motor: the motors reported stopped (ESC status; PX4 fd_motor with motor_failure_mask, which also
  carries an injected failure, FailureDetector::publishStatus) and those the model-based detector
  (motor_failure_detector.py) names from the gyro; gated by FD_ACT_EN.
The commander decides what happens (failsafe.cpp: fd_critical_failure -> Terminate unless
CBRK_FLIGHTTERM blocks it, Disarm in the first seconds after arming; fd_motor_failure ->
COM_ACT_FAIL_ACT). Times in simulation time (integer microseconds); a NaN attitude never triggers.
"""
from __future__ import annotations

import math

_NOT_SINCE = -1


class _Hysteresis:
    """PX4 systemlib::Hysteresis with a rising delay only: true once the condition held for delay."""

    def __init__(self) -> None:
        self._since_us = _NOT_SINCE
        self.state = False

    def update(self, condition: bool, t_us: int, delay_s: float) -> bool:
        if not condition:
            self._since_us = _NOT_SINCE
            self.state = False
        else:
            if self._since_us == _NOT_SINCE:
                self._since_us = t_us
            self.state = t_us - self._since_us >= delay_s * 1_000_000
        return self.state


class FailureDetector:
    """Attitude failure (roll, pitch) and the failed motors, updated once per commander step."""

    def __init__(self) -> None:
        self._roll = _Hysteresis()
        self._pitch = _Hysteresis()
        self.motor_failure_mask = 0        # bit i: motor i (0-based) failed (reported or detected)

    @property
    def roll_failure(self) -> bool:
        return self._roll.state

    @property
    def pitch_failure(self) -> bool:
        return self._pitch.state

    @property
    def attitude_failure(self) -> bool:
        """PX4 fd_critical_failure (roll or pitch)."""
        return self._roll.state or self._pitch.state

    def update_attitude(self, t_us: int, armed: bool, roll_rad: float, pitch_rad: float, cfg) -> bool:
        """cfg: fd_fail_r / fd_fail_p (deg), fd_fail_r_ttri / fd_fail_p_ttri (s). Returns attitude_failure."""
        max_roll = math.radians(abs(cfg.fd_fail_r))
        max_pitch = math.radians(abs(cfg.fd_fail_p))
        roll_bad = armed and max_roll > 0.0 and abs(roll_rad) > max_roll        # NaN compares False
        pitch_bad = armed and max_pitch > 0.0 and abs(pitch_rad) > max_pitch
        self._roll.update(roll_bad, t_us, cfg.fd_fail_r_ttri)
        self._pitch.update(pitch_bad, t_us, cfg.fd_fail_p_ttri)
        return self.attitude_failure

    def update_motors(self, reported_mask: int, detected_mask: int, enabled: bool) -> int:
        """The failed motors: reported (ESC status, injected) or detected; 0 when FD_ACT_EN is 0.
        Returns the bits that are new since the last update."""
        mask = (int(reported_mask) | int(detected_mask)) if enabled else 0
        new = mask & ~self.motor_failure_mask
        self.motor_failure_mask = mask
        return new

    def describe(self) -> str:
        """The attitude failure in words: "roll" / "pitch" / "roll and pitch"."""
        axes = [name for name, bad in (("roll", self._roll.state), ("pitch", self._pitch.state)) if bad]
        return " and ".join(axes)
