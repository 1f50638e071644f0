"""The battery failsafe: what the commander does at each battery warning level, and whether the
battery lets it arm.

    fs = BatteryFailsafe(battery)          # battery: .connected, .charge_state, .remaining (None: no battery)
    response = fs.update(armed, in_air, mode, home_set, low_bat_act)   # a BatteryResponse, else None
    fs.arming_check(arm_bat_min) -> Check  # "battery", appended to the preflight checks
    fs.level                               # the MAV_BATTERY_CHARGE_STATE the commander holds
    fs.acting                              # a Return / Land it started is still the mode flown

As PX4 (commander failsafe/failsafe.cpp checkStateAndMode and fromBatteryWarningActParam, the texts
of failsafe/framework.cpp notifyUser, HealthAndArmingChecks/checks/batteryCheck.cpp):
- the level the commander holds only rises while armed, and follows the battery while disarmed;
- LOW warns ("Low battery level, return advised");
- CRITICAL: COM_LOW_BAT_ACT 1 or 3 Return, 2 Land, 0 warns ("Critical battery level, land now");
- EMERGENCY: 1 Return, 2 or 3 Land, 0 warns ("Emergency battery level, land immediately");
- a level no worse than the one at arming only warns (a forced arming on a critical pack does not
  start a Return at once);
- arming is refused at CRITICAL or worse, and below COM_ARM_BAT_MIN when that is positive.
The response is answered once per level: Return without a home lands, a Return is not started
over a Land (PX4 framework.cpp: "If already landing, do not go into RTL"), the mode already flying
is not restarted, and nothing starts on the ground. A ground station may change the mode
afterwards (PX4 lets the user take over a battery failsafe). The commander carries the response
out and announces it.

Deviation from PX4: PX4 holds for COM_FAIL_ACT_T (default 5 s) before a failsafe action; this
commander has no such delay (as its link-loss and geofence failsafes) and acts at the first
commander step that sees the level.
"""
from __future__ import annotations

from dataclasses import dataclass

from autopilot import events as ev
from autopilot.battery import CHARGE_STATE_CRITICAL, CHARGE_STATE_EMERGENCY, CHARGE_STATE_LOW, CHARGE_STATE_OK
from autopilot.commander import failsafes
from autopilot.commander.checks import Check
from autopilot.commander.params import (
    LOW_BAT_ACT_LAND, LOW_BAT_ACT_RETURN, LOW_BAT_ACT_RETURN_OR_LAND, LOW_BAT_ACT_WARNING,
)
from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_LAND, SUB_AUTO_RTL

CHECK_NAME = "battery"
NO_BATTERY = 0                        # MAV_BATTERY_CHARGE_STATE_UNDEFINED: nothing simulated
_MODE_OF = {failsafes.RETURN: (MAIN_AUTO, SUB_AUTO_RTL), failsafes.LAND: (MAIN_AUTO, SUB_AUTO_LAND)}
# per level: (severity, warning text, the level's words in a failsafe announcement, VehicleStatus.failsafe)
_LEVELS = {
    CHARGE_STATE_LOW: (ev.WARNING, "Low battery level, return advised", "low battery level", "Battery low"),
    CHARGE_STATE_CRITICAL: (ev.CRITICAL, "Critical battery level, land now", "critical battery level",
                            "Battery critical"),
    CHARGE_STATE_EMERGENCY: (ev.EMERGENCY, "Emergency battery level, land immediately", "emergency battery level",
                             "Battery emergency"),
}
FAILSAFE_TEXTS = frozenset(words[3] for words in _LEVELS.values())   # VehicleStatus.failsafe values it sets


@dataclass(frozen=True)
class BatteryResponse:
    level: int                 # MAV_BATTERY_CHARGE_STATE that caused it
    action: str | None         # failsafes.RETURN / LAND, or None: a warning only
    severity: int              # MAV_SEVERITY of the announcement
    text: str                  # the STATUSTEXT
    failsafe: str | None       # VehicleStatus.failsafe while the action stands ("Battery critical"), None for a warning


def action_for(level: int, low_bat_act: int) -> str | None:
    """The action COM_LOW_BAT_ACT asks for at a warning level (PX4 fromBatteryWarningActParam), None: warn."""
    if level == CHARGE_STATE_CRITICAL:
        if low_bat_act in (LOW_BAT_ACT_RETURN, LOW_BAT_ACT_RETURN_OR_LAND):
            return failsafes.RETURN
        if low_bat_act == LOW_BAT_ACT_LAND:
            return failsafes.LAND
    elif level == CHARGE_STATE_EMERGENCY:
        if low_bat_act == LOW_BAT_ACT_RETURN:
            return failsafes.RETURN
        if low_bat_act in (LOW_BAT_ACT_LAND, LOW_BAT_ACT_RETURN_OR_LAND):
            return failsafes.LAND
    return None


class BatteryFailsafe:
    def __init__(self, battery) -> None:
        self._battery = battery
        self.level = self._battery_level()
        self._acting_mode: tuple[int, int] | None = None   # mode of the Return / Land it started
        self._armed = False
        self._level_at_arming = CHARGE_STATE_OK

    # ------------------------------------------------------------------ per commander step
    def update(self, armed: bool, in_air: bool, mode: tuple[int, int], home_set: bool,
               low_bat_act: int = LOW_BAT_ACT_WARNING) -> BatteryResponse | None:
        now = self._battery_level()
        just_armed = armed and not self._armed
        self._armed = armed
        if mode != self._acting_mode:
            self._acting_mode = None                        # done, or a ground station took over
        if not armed:
            self.level, self._acting_mode = now, None
            return None
        if just_armed:
            self._level_at_arming = self.level = now
            return self._warning(now) if now >= CHARGE_STATE_LOW else None
        if now <= self.level:
            return None
        self.level = now
        act = low_bat_act if now > self._level_at_arming else LOW_BAT_ACT_WARNING
        action = action_for(now, act)
        if action == failsafes.RETURN and not home_set:
            action = failsafes.LAND
        if action == failsafes.RETURN and mode == _MODE_OF[failsafes.LAND]:
            action = None                                   # already landing: no Return over it
        if action is None or not in_air or mode == _MODE_OF[action]:
            return self._warning(now)                       # nothing new to start
        self._acting_mode = _MODE_OF[action]
        severity, _, words, status = _LEVELS[now]
        return BatteryResponse(now, action, severity,
                               f"Failsafe: {words} ({self._percent()}), {failsafes.ANNOUNCEMENTS[action]}", status)

    @property
    def acting(self) -> bool:
        """A Return / Land this failsafe started is still the mode flown."""
        return self._acting_mode is not None

    def arming_check(self, arm_bat_min: float) -> Check:
        """Refused at CRITICAL or worse, or below COM_ARM_BAT_MIN when positive (PX4 batteryCheck.cpp
        "Low battery")."""
        level = self._battery_level()
        if level >= CHARGE_STATE_CRITICAL:
            return Check(CHECK_NAME, False, f"Low battery ({self._percent()}, {_LEVELS[level][2]})")
        if arm_bat_min > 0.0 and level != NO_BATTERY and self._battery.remaining < arm_bat_min:
            return Check(CHECK_NAME, False,
                         f"Low battery ({self._percent()}, below COM_ARM_BAT_MIN {100.0 * arm_bat_min:.0f} %)")
        return Check(CHECK_NAME, True, "")

    # ------------------------------------------------------------------ internals
    def _battery_level(self) -> int:
        battery = self._battery
        if battery is None or not battery.connected:
            return NO_BATTERY
        return int(battery.charge_state)

    def _percent(self) -> str:
        return f"{100.0 * self._battery.remaining:.1f} % remaining"

    def _warning(self, level: int) -> BatteryResponse:
        severity, text, _, _ = _LEVELS[level]
        return BatteryResponse(level, None, severity, f"{text} ({self._percent()})", None)
