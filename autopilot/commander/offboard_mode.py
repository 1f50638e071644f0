"""OFFBOARD (PX4 main mode 6): when it may be entered, when its setpoint stream counts as lost, and
the way back into it after an offboard-loss failsafe. Pure logic on simulation time; the commander
switches modes and announces (state_machine.py).

- The stream is available while the last setpoint is newer than COM_OF_LOSS_T and the estimate
  it needs is valid: a position setpoint a position estimate, a velocity one a velocity estimate,
  an acceleration one an attitude (PX4 HealthAndArmingChecks/checks/offboardCheck.cpp). OFFBOARD
  needs the attitude estimate whatever it flies (PX4 ModeUtil/mode_requirements.cpp).
- Armed, switching to OFFBOARD needs the stream; disarmed the switch is always accepted (PX4
  UserModeIntention::change: "Always allow mode change while disarmed") and arming then needs it.
  A refused switch is PX4's "Switching to Offboard is currently not available" with the failing
  requirement "No offboard signal" (PX4 Commander::printRejectMode, checks/modeCheck.cpp), and
  COMMAND_ACK TEMPORARILY_REJECTED (PX4 Commander.cpp, VEHICLE_CMD_DO_SET_MODE).
- Armed in OFFBOARD, a stream that stops being available is lost once: COM_OBL_RC_ACT's response
  runs at once (PX4 adds the offboard-loss action with user takeover allowed, so no COM_FAIL_ACT_T
  hold delay: failsafe.cpp checkModeFallback, framework.cpp).
- The fallback mode is left again for OFFBOARD when the stream comes back while the vehicle is
  still in it (PX4 keeps OFFBOARD as the user's intended mode and clears the fallback when its
  condition clears); any other mode change, or a disarm, ends that.
"""
from __future__ import annotations

from autopilot.commander.offboard_signal import POSITION, VELOCITY, OffboardSignal
from autopilot.commander.px4_modes import MAIN_OFFBOARD

OFFBOARD_MODE = (MAIN_OFFBOARD, 0)
NO_SIGNAL = "No offboard signal"                                          # PX4 modeCheck.cpp
SWITCH_REFUSED = "Switching to Offboard is currently not available"       # PX4 Commander::printRejectMode
NO_ATTITUDE = "No valid attitude estimate"                                # PX4 modeCheck.cpp
LOST = "lost"             # OffboardMode.update: the stream was lost in OFFBOARD (run COM_OBL_RC_ACT)
REGAINED = "regained"     # the stream is back while the offboard-loss fallback flies: return to OFFBOARD


class OffboardMode:
    """The offboard setpoint stream (`signal`) and what its presence means for the mode."""

    def __init__(self) -> None:
        self.signal = OffboardSignal()
        self._fallback_mode: tuple[int, int] | None = None   # the mode an offboard loss switched to
        self._loss_handled = False

    @property
    def fallback_mode(self) -> tuple[int, int] | None:
        """The mode the last offboard loss switched to, while it flies (None: none)."""
        return self._fallback_mode

    def unavailable_reason(self, t_us: int, timeout_s: float, flags) -> str | None:
        """Why OFFBOARD cannot fly now (None: it can); flags: the estimator's EstimatorFlags."""
        if not flags.attitude_ok:
            return NO_ATTITUDE
        if not self.signal.recent(t_us, timeout_s):          # never received: not recent either
            return NO_SIGNAL
        controls = self.signal.latest.controls
        if POSITION in controls:
            valid = flags.position_ok
        elif VELOCITY in controls:
            valid = flags.velocity_ok
        else:
            valid = True          # an acceleration, attitude or rates: the attitude estimate, checked above
        return None if valid else NO_SIGNAL

    def fell_back_to(self, mode: tuple[int, int]) -> None:
        """The offboard-loss response switched to `mode`: a stream that comes back while it flies
        returns to OFFBOARD (update: REGAINED)."""
        self._fallback_mode = mode

    def update(self, t_us: int, timeout_s: float, flags, mode: tuple[int, int], armed: bool) -> str | None:
        """One commander step: LOST (once per loss, armed in OFFBOARD), REGAINED (the stream is back
        while the fallback mode still flies) or None."""
        if mode != OFFBOARD_MODE and self._fallback_mode is None:
            self._loss_handled = False
            return None                                      # nothing to watch: the stream is not asked of
        available = self.unavailable_reason(t_us, timeout_s, flags) is None
        if mode != OFFBOARD_MODE or available:
            self._loss_handled = False
        if self._fallback_mode is not None and (mode != self._fallback_mode or not armed):
            self._fallback_mode = None
        if armed and mode == OFFBOARD_MODE and not available and not self._loss_handled:
            self._loss_handled = True
            return LOST
        if self._fallback_mode is not None and available:
            self._fallback_mode = None
            return REGAINED
        return None
