"""The position-loss failsafe: what PX4's failsafe framework does when the flown mode can no longer
run because the estimator has no valid horizontal position (GPS lost, jammed, rejected).

Facts from PX4 src/modules/commander/failsafe/failsafe.cpp (checkModeFallback: a mode that cannot
run falls back to RTL), framework.cpp (getSelectedAction: RTL -> Land -> Descend -> Terminate,
the first mode that can run; notifyUser's texts) and ModeUtil/mode_requirements.cpp (Hold,
Mission, Return, Takeoff, Land, Orbit need a local position, Return and Mission a global one too;
Descend needs only attitude, rates and a local altitude):

- armed and in the air in a mode needing a position (POSCTL included), an invalid horizontal
  position for COM_POS_FS_DELAY seconds (PX4 commander, "Delay after loss of position before the
  failsafe is triggered") starts Descend, announced "Failsafe activated: Autopilot disengaged,
  switching to Descend"; POSCTL flown on the sticks (a manual control signal present) falls back
  to ALTCTL instead ("... switching to Altitude", PX4 checkModeFallback PosCtrl -> AltCtrl); without
  a valid altitude neither can run: Terminate ("Failsafe activated: switching to Terminate");
- the fallback clears when its condition does (PX4 ClearCondition WhenConditionClears): once the
  position is valid again the vehicle goes back to the mode it was in, or holds there (a takeoff
  or a Land interrupted holds, then the user chooses);
- disarmed or landed nothing happens (PX4 getSelectedAction: no action while disarmed).
Mode switches to the position modes are refused meanwhile by the commander's own position checks.
All times in simulation time (integer microseconds).
"""
from __future__ import annotations

from autopilot.commander.px4_modes import (
    MAIN_AUTO, MAIN_OFFBOARD, MAIN_POSCTL, SUB_AUTO_LAND, SUB_AUTO_LOITER, SUB_AUTO_MISSION, SUB_AUTO_RTL,
    SUB_AUTO_TAKEOFF, SUB_POSCTL_ORBIT,
)

DESCEND = "descend"
ALTITUDE = "altitude"          # ALTCTL: POSCTL flown on the sticks falls back to it (PX4 FallbackAltCtrl)
TERMINATE = "terminate"
REGAINED = "regained"
DESCEND_TEXT = "Failsafe activated: Autopilot disengaged, switching to Descend"   # PX4 framework.cpp notifyUser
ALTITUDE_TEXT = "Failsafe activated: Autopilot disengaged, switching to Altitude"
TERMINATE_TEXT = "Failsafe activated: switching to Terminate"
REGAINED_TEXT = "Position estimate valid again: failsafe cleared"
FAILSAFE_NAME = "Position lost"         # VehicleStatus.failsafe while Descend flies
# Modes that need a horizontal position (PX4 mode_requirements.cpp, mode_req_local_position);
# OFFBOARD is watched by its own check (offboard_mode.py: a position setpoint without a position).
POSITION_MODES = frozenset({
    (MAIN_POSCTL, 0), (MAIN_POSCTL, SUB_POSCTL_ORBIT), (MAIN_AUTO, SUB_AUTO_LOITER), (MAIN_AUTO, SUB_AUTO_MISSION),
    (MAIN_AUTO, SUB_AUTO_RTL), (MAIN_AUTO, SUB_AUTO_TAKEOFF), (MAIN_AUTO, SUB_AUTO_LAND),
})
# Modes a regained position returns to; the rest (a takeoff, a landing cut short) hold.
RESUMED_MODES = frozenset({(MAIN_POSCTL, 0), (MAIN_AUTO, SUB_AUTO_LOITER), (MAIN_AUTO, SUB_AUTO_MISSION),
                           (MAIN_AUTO, SUB_AUTO_RTL)})
_NEVER = -1


class PositionLossFailsafe:
    """When the horizontal position went invalid, and whether Descend flies for it."""

    def __init__(self) -> None:
        self._invalid_since_us = _NEVER
        self.active = False                  # Descend (or ALTCTL) is flying for a position loss
        self.fallback = DESCEND              # which one
        self.intended_mode: tuple[int, int] | None = None   # the mode it interrupted

    def update(self, t_us: int, flags, mode: tuple[int, int] | None, armed: bool, flying: bool,
               delay_s: float, sticks_present: bool = False) -> str | None:
        """DESCEND, ALTITUDE, TERMINATE, REGAINED or None, at one commander step. flags: EstimatorFlags;
        mode: (main, sub) flown now (None: a fallback flies already); delay_s: COM_POS_FS_DELAY;
        sticks_present: a manual control signal (POSCTL then falls back to ALTCTL, PX4 checkModeFallback)."""
        if flags.position_xy_ok:
            self._invalid_since_us = _NEVER
            if self.active:
                self.active = False
                return REGAINED
            return None
        if self._invalid_since_us == _NEVER:
            self._invalid_since_us = int(t_us)
        if not armed or not flying:
            self.active = False
            return None
        if self.active or mode not in POSITION_MODES or mode == (MAIN_OFFBOARD, 0):
            return None
        if t_us - self._invalid_since_us < delay_s * 1_000_000:
            return None
        self.active = True
        self.intended_mode = mode
        if not (flags.position_z_ok and flags.gyro_ok):
            return TERMINATE
        self.fallback = ALTITUDE if mode == (MAIN_POSCTL, 0) and sticks_present else DESCEND
        return self.fallback

    def end(self) -> None:
        """The vehicle landed or disarmed, or the user chose a mode that can run: no more fallback."""
        self.active = False
