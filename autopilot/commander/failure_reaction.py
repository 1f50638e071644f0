"""What the commander does about the failure detector's findings, as PX4's failsafe.cpp decides it
(Failsafe::checkStateAndMode and fromActuatorFailureActParam):

- an attitude failure (fd_critical_failure) within the spool-up time plus 3 s after arming:
  Disarm (the vehicle has not really left the ground: PX4 "Handle fails during the early takeoff
  phase"); later Terminate, unless the CBRK_FLIGHTTERM circuit breaker (121212) blocks it: then
  a warning only (PX4's default);
- the gyro or the accelerometer lost for IMU_LOSS_TIMEOUT_US (a single IMU here): no mode can run, not even Descend
  (mode_requirements.cpp: every mode but Termination needs the angular velocity and the attitude),
  and getSelectedAction's fallback chain ends in Terminate;
- a motor failure (fd_motor_failure): COM_ACT_FAIL_ACT, 0 warning only, 1 Hold, 2 Land,
  3 Return, 4 Terminate. Hold, Land and Return are the failsafes.py responses the commander
  carries out (a Land without a position descends, position_loss.py).
"""
from __future__ import annotations

from autopilot.commander import failsafes
from autopilot.commander.params import (
    ACT_FAIL_HOLD, ACT_FAIL_LAND, ACT_FAIL_RETURN, ACT_FAIL_TERMINATE, CBRK_FLIGHTTERM_KEY,
)

TERMINATE = "terminate"
DISARM_EARLY = "disarm"
WARN_ONLY = "warn"
SPOOLUP_TIME_S = 1.0            # PX4 COM_SPOOLUP_TIME default (commander_params.c), not a parameter here
EARLY_TAKEOFF_US = int((SPOOLUP_TIME_S + 3.0) * 1_000_000)   # PX4 failsafe.cpp: spoolup + 3 s


def attitude_failure_action(since_arming_us: int, cbrk_flightterm: int) -> str:
    """DISARM_EARLY, TERMINATE or WARN_ONLY for an attitude failure since_arming_us after arming."""
    if since_arming_us < EARLY_TAKEOFF_US:
        return DISARM_EARLY
    if int(cbrk_flightterm) != CBRK_FLIGHTTERM_KEY:
        return TERMINATE
    return WARN_ONLY


def motor_failure_response(action: int) -> str:
    """WARN_ONLY, TERMINATE or a failsafes.py response (HOLD, LAND, RETURN) for COM_ACT_FAIL_ACT."""
    return {ACT_FAIL_HOLD: failsafes.HOLD, ACT_FAIL_LAND: failsafes.LAND, ACT_FAIL_RETURN: failsafes.RETURN,
            ACT_FAIL_TERMINATE: TERMINATE}.get(int(action), WARN_ONLY)


IMU_LOSS_TIMEOUT_US = 1_000_000   # no healthy IMU data this long: lost (the 1 s of this stack's sensor checks,
                                  # estimator SENSOR_TIMEOUT_US; a single out-of-range sample, a hard touchdown, is not)


class ImuLossWatch:
    """Whether the estimator has had no healthy gyro or accelerometer data for IMU_LOSS_TIMEOUT_US."""

    def __init__(self) -> None:
        self._bad_since_us = -1

    def lost(self, t_us: int, flags) -> bool:
        """flags: EstimatorFlags at sim time t_us (us)."""
        if flags.gyro_ok and flags.accel_ok:
            self._bad_since_us = -1
            return False
        if self._bad_since_us < 0:
            self._bad_since_us = int(t_us)
        return t_us - self._bad_since_us >= IMU_LOSS_TIMEOUT_US
