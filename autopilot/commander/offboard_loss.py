"""What COM_OBL_RC_ACT asks for when the offboard setpoints stop, as PX4 chooses it.

PX4 (failsafe/failsafe.cpp fromOffboardLossActParam, failsafe/framework.cpp getSelectedAction):
0 Position, 1 Altitude and 2 Manual (Stabilized) ask for POSCTL, ALTCTL and STABILIZED; a mode that
cannot run falls through the chain FallbackPosCtrl -> FallbackAltCtrl -> FallbackStab -> Hold ->
Return -> Land. The three manual modes need manual control input (PX4 mode requirements,
mode_req_manual_control), so without the sticks the chain ends in Hold; with them POSCTL also needs
a position estimate and ALTCTL a height, which the commander finds out when it asks for the mode
(a refused fallback holds). 3 Return: RETURN, LAND without a home (RTL cannot run); on the ground it
holds (PX4's RTL does not take off: navigator rtl.cpp). 4 Land, 5 Hold. 6 Terminate, 7 Disarm:
DISARM (this stack's termination is motors off, as NAV_DLL_ACT 5).
"""
from __future__ import annotations

from autopilot.commander.failsafes import DISARM, HOLD, LAND, POSITION, RETURN
from autopilot.commander.params import (
    OBL_ACT_ALTITUDE, OBL_ACT_DISARM, OBL_ACT_LAND, OBL_ACT_MANUAL, OBL_ACT_POSITION, OBL_ACT_RETURN,
    OBL_ACT_TERMINATE,
)
from autopilot.commander.px4_modes import MAIN_ALTCTL, MAIN_POSCTL, MAIN_STABILIZED

ALTITUDE = "altitude"          # ALTCTL on the sticks
STABILIZED = "stabilized"      # STABILIZED on the sticks
# the responses that fly a manual mode: the PX4 main mode each asks for
MANUAL_FALLBACK_MODES = {POSITION: MAIN_POSCTL, ALTITUDE: MAIN_ALTCTL, STABILIZED: MAIN_STABILIZED}
ANNOUNCEMENTS = {ALTITUDE: "switching to ALTCTL", STABILIZED: "switching to STABILIZED"}
_MANUAL_ACTIONS = {OBL_ACT_POSITION: POSITION, OBL_ACT_ALTITUDE: ALTITUDE, OBL_ACT_MANUAL: STABILIZED}


def offboard_loss_response(action: int, sticks_present: bool, home_set: bool, landed: bool) -> str:
    """DISARM, RETURN, LAND, HOLD, POSITION, ALTITUDE or STABILIZED for a COM_OBL_RC_ACT value
    (module docstring); sticks_present: a manual control signal is present now."""
    if action in (OBL_ACT_TERMINATE, OBL_ACT_DISARM):
        return DISARM
    if action in _MANUAL_ACTIONS:
        return _MANUAL_ACTIONS[action] if sticks_present else HOLD
    if action == OBL_ACT_RETURN:
        return HOLD if landed else (RETURN if home_set else LAND)
    if action == OBL_ACT_LAND:
        return LAND
    return HOLD
