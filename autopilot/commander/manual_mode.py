"""The manual modes (PX4 MANUAL 1, ALTCTL 2, POSCTL 3, ACRO 5, STABILIZED 7) and the manual control
signal's part in the commander: when a manual mode may be entered and armed in, when the signal
counts as lost (NAV_RCL_ACT) or regained, and when moving the sticks takes over an auto or offboard
mode (COM_RC_OVERRIDE). Pure logic on simulation time (and the signal's wall clock); the commander
switches modes and announces (state_machine.py). PX4 v1.14 is the reference:

- Modes: MANUAL is Stabilized on a multicopter (PX4 ModeUtil/control_mode.cpp: attitude and rate
  control for rotary wings). ALTCTL and POSCTL control the climb rate; MANUAL, STABILIZED and ACRO
  take the throttle as thrust. All but POSCTL need the sticks ("No manual control input", PX4
  HealthAndArmingChecks/checks/modeCheck.cpp) and an attitude estimate, ALTCTL also a height; POSCTL
  without sticks holds where the vehicle stops (this stack's GCS-commanded hold, as before).
  Armed, a switch to a mode that cannot run is refused as PX4's Commander::printRejectMode words it
  ("Switching to Altitude is currently not available: No manual control input"), a temporary
  refusal; disarmed it is accepted (PX4 UserModeIntention: "Always allow mode change while
  disarmed") and arming then needs what the mode needs.
- Arming with sticks (PX4 Commander::arm): in a climb-rate mode the throttle must not be above
  centre ("Arming denied: throttle above center", throttle > 0.2); in a thrust mode it must be low
  ("Arming denied: high throttle", throttle >= -0.8).
- Loss: armed, no sample for COM_RC_LOSS_T on both clocks (manual_signal.py) once the signal was
  present while armed (PX4 failsafe.cpp ignores it when it was already lost at arming), outside the
  COM_RCL_EXCEPT modes, COM_RC_IN_MODE not 4: LOST once per loss (NAV_RCL_ACT runs); REGAINED at
  the next sample. A Hold it caused hands back to the mode before (PX4 clears a Hold failsafe when
  its condition clears); Return and Land stay until the user changes the mode (PX4
  ClearCondition::OnModeChangeOrDisarm).
- Override: armed in the air in an auto mode (COM_RC_OVERRIDE bit 0; not while a battery or
  geofence failsafe acts) or in OFFBOARD (bit 1), a stick deflected more than COM_RC_STICK_OV
  percent of half its range from where it was when the mode began (the throttle unless bit 2):
  OVERRIDE, the commander switches to POSCTL ("Pilot took over using sticks", PX4 Commander.cpp).
  PX4 v1.14 measures the stick's speed instead (a filtered difference of consecutive samples,
  ManualControl.cpp); a deflection reads the same at any --speed, a sample-to-sample speed does not.
"""
from __future__ import annotations

import time
from typing import Callable, Hashable, NamedTuple

from autopilot.commander.manual_params import (
    NAMES as PARAM_NAMES, OVERRIDE_AUTO, OVERRIDE_IGNORE_THROTTLE, OVERRIDE_OFFBOARD, RC_IN_DISABLED,
    RC_IN_JOYSTICK_ONLY, RC_IN_KEEP_FIRST, RC_IN_RC_ONLY, RCL_EXCEPT_HOLD, RCL_EXCEPT_MISSION, RCL_EXCEPT_OFFBOARD,
    ManualConfig,
)
from autopilot.commander.manual_signal import ManualControlSignal, ManualSticks
from autopilot.commander.status import MANUAL_SIGNAL_DISABLED, MANUAL_SIGNAL_MISSING, MANUAL_SIGNAL_PRESENT
from autopilot.commander.px4_modes import (
    MAIN_ACRO, MAIN_ALTCTL, MAIN_AUTO, MAIN_MANUAL, MAIN_OFFBOARD, MAIN_POSCTL, MAIN_STABILIZED, SUB_AUTO_LOITER,
    SUB_AUTO_MISSION, SUB_AUTO_TAKEOFF,
)
from autopilot.navigator.manual import ACRO, ALTITUDE, POSITION, STABILIZED


class ManualModeSpec(NamedTuple):
    kind: str                  # what the navigator's manual task flies (navigator/manual.py)
    px4_name: str              # PX4's name of the mode in its messages (mode_util nav_state_names)
    climb_rate: bool           # climb-rate controlled (PX4 flag_control_climb_rate_enabled)
    needs_sticks: bool


SPECS = {
    MAIN_MANUAL: ManualModeSpec(STABILIZED, "Manual", False, True),
    MAIN_ALTCTL: ManualModeSpec(ALTITUDE, "Altitude", True, True),
    MAIN_POSCTL: ManualModeSpec(POSITION, "Position", True, False),
    MAIN_ACRO: ManualModeSpec(ACRO, "Acro", False, True),
    MAIN_STABILIZED: ManualModeSpec(STABILIZED, "Stabilized", False, True),
}
MANUAL_MODES = frozenset((main, 0) for main in SPECS)

NO_MANUAL_INPUT = "No manual control input"              # PX4 modeCheck.cpp
NO_ATTITUDE = "No valid attitude estimate"               # PX4 modeCheck.cpp
NO_ALTITUDE = "No valid altitude estimate"               # PX4 modeCheck.cpp
TAKEOVER = "Pilot took over using sticks"                # PX4 Commander.cpp (COM_RC_OVERRIDE)
THROTTLE_ABOVE_CENTRE = "throttle above center"          # PX4 Commander::arm
HIGH_THROTTLE = "high throttle"                          # PX4 Commander::arm
THROTTLE_CENTRE_LIMIT = 0.2                              # PX4 Commander: _is_throttle_above_center
THROTTLE_LOW_LIMIT = -0.8                                # PX4 Commander: _is_throttle_low

LOST = "lost"              # ManualMode.update: the signal was lost (run NAV_RCL_ACT)
REGAINED = "regained"      # it came back after a loss
OVERRIDE = "override"      # the sticks moved in an auto / offboard mode: switch to POSCTL

_AUTO_EXCEPTIONS = {(MAIN_AUTO, SUB_AUTO_MISSION): RCL_EXCEPT_MISSION, (MAIN_AUTO, SUB_AUTO_LOITER): RCL_EXCEPT_HOLD,
                    (MAIN_AUTO, SUB_AUTO_TAKEOFF): RCL_EXCEPT_HOLD, (MAIN_OFFBOARD, 0): RCL_EXCEPT_OFFBOARD}


def switch_refused_text(main_mode: int) -> str:
    return f"Switching to {SPECS[main_mode].px4_name} is currently not available"


class ManualMode:
    """The manual control signal (`signal`), its configuration and what it means for the modes."""

    def __init__(self, params, wall_clock: Callable[[], float] = time.monotonic) -> None:
        self.signal = ManualControlSignal(wall_clock)
        self._params = params
        self.config = ManualConfig.from_params(params)
        if hasattr(params, "subscribe"):
            params.subscribe(self._on_param_change)
        self._was_armed = False
        self._lost_at_arming = True
        self._loss_handled = False
        self._fallback: tuple[tuple[int, int], tuple[int, int]] | None = None   # (mode before, Hold it went to)
        self._override_mode: tuple[int, int] | None = None
        self._override_ref: ManualSticks | None = None

    # ------------------------------------------------------------------ the signal
    def note(self, sticks: ManualSticks, t_us: int, source: Hashable) -> bool:
        """Sticks from a source (a hashable naming the link and sender) at t_us; False when
        COM_RC_IN_MODE refuses them (0: RC only, 4: disabled) or another source keeps the signal."""
        mode = self.config.com_rc_in_mode
        if mode in (RC_IN_RC_ONLY, RC_IN_DISABLED):
            return False
        return self.signal.note(sticks, t_us, source, self.config.com_rc_loss_t,
                                keep_first=mode in (RC_IN_JOYSTICK_ONLY, RC_IN_KEEP_FIRST))

    def present(self, t_us: int) -> bool:
        return self.signal.present(t_us, self.config.com_rc_loss_t)

    def signal_state(self, t_us: int) -> str:
        """VehicleStatus.manual_signal: MANUAL_SIGNAL_DISABLED with COM_RC_IN_MODE 4, else PRESENT or MISSING."""
        if self.config.com_rc_in_mode == RC_IN_DISABLED:
            return MANUAL_SIGNAL_DISABLED
        return MANUAL_SIGNAL_PRESENT if self.present(t_us) else MANUAL_SIGNAL_MISSING

    def sticks(self, t_us: int) -> ManualSticks:
        """The sticks the manual task flies: the latest while present, else centred."""
        return self.signal.sticks(t_us, self.config.com_rc_loss_t)

    # ------------------------------------------------------------------ the modes
    def unavailable_reason(self, main_mode: int, flags, t_us: int) -> str | None:
        """Why a manual mode cannot fly now (None: it can); flags: the estimator's EstimatorFlags.
        POSCTL's position requirement is the commander's (it holds without sticks)."""
        spec = SPECS[main_mode]
        if not flags.attitude_ok:
            return NO_ATTITUDE
        if spec.kind == ALTITUDE and not flags.position_z_ok:
            return NO_ALTITUDE
        if spec.needs_sticks and not self.present(t_us):
            return NO_MANUAL_INPUT
        return None

    def arming_refusal(self, main_mode: int, flags, t_us: int) -> str | None:
        """What refuses arming in a manual mode (None: nothing): its requirements, then the throttle
        rule while the sticks are present."""
        reason = self.unavailable_reason(main_mode, flags, t_us)
        if reason is not None:
            return reason
        if not self.present(t_us):
            return None
        throttle = self.signal.latest.throttle
        if SPECS[main_mode].climb_rate:
            return THROTTLE_ABOVE_CENTRE if throttle > THROTTLE_CENTRE_LIMIT else None
        return HIGH_THROTTLE if throttle >= THROTTLE_LOW_LIMIT else None

    # ------------------------------------------------------------------ loss and override
    def fell_back(self, mode_before: tuple[int, int], hold_mode: tuple[int, int]) -> None:
        """The loss response was a Hold (hold_mode) out of mode_before: a signal that comes back while
        the Hold flies hands back (return_mode)."""
        self._fallback = (mode_before, hold_mode)

    def return_mode(self, mode: tuple[int, int]) -> tuple[int, int] | None:
        """At REGAINED: the mode to go back to (the one before a loss Hold still flown), else None."""
        fallback, self._fallback = self._fallback, None
        if fallback is not None and fallback[1] == mode:
            return fallback[0]
        return None

    def update(self, t_us: int, mode: tuple[int, int], armed: bool, landed: bool, override_blocked: bool) -> str | None:
        """One commander step: LOST, REGAINED, OVERRIDE or None."""
        present = self.present(t_us)
        if armed and not self._was_armed:
            self._lost_at_arming = not present
        elif present:
            self._lost_at_arming = False
        self._was_armed = armed
        if self._fallback is not None and self._fallback[1] != mode:
            self._fallback = None                       # the user (or another failsafe) changed the mode
        if present:
            if self._loss_handled:
                self._loss_handled = False
                self._override_mode = None
                return REGAINED
            return OVERRIDE if self._sticks_took_over(mode, armed, landed, override_blocked) else None
        self._override_ref = None
        if (armed and not self._lost_at_arming and not self._loss_handled and self.signal.received_us >= 0
                and self.config.com_rc_in_mode != RC_IN_DISABLED and not self._excepted(mode)):
            self._loss_handled = True
            return LOST
        return None

    def _excepted(self, mode: tuple[int, int]) -> bool:
        return bool(self.config.com_rcl_except & _AUTO_EXCEPTIONS.get(mode, 0))

    def _sticks_took_over(self, mode: tuple[int, int], armed: bool, landed: bool, blocked: bool) -> bool:
        bits = self.config.com_rc_override
        eligible = armed and not landed and not blocked and (
            (mode[0] == MAIN_AUTO or mode == (MAIN_POSCTL, 1)) and bits & OVERRIDE_AUTO
            or mode[0] == MAIN_OFFBOARD and bits & OVERRIDE_OFFBOARD)
        if mode != self._override_mode or not eligible:
            self._override_mode = mode
            self._override_ref = self.signal.latest if eligible else None
            return False
        if self._override_ref is None:
            self._override_ref = self.signal.latest
            return False
        ref, now = self._override_ref, self.signal.latest
        limit = self.config.com_rc_stick_ov / 100.0
        moved = (abs(now.pitch - ref.pitch) > limit or abs(now.roll - ref.roll) > limit
                 or abs(now.yaw - ref.yaw) > limit
                 or (not bits & OVERRIDE_IGNORE_THROTTLE and abs(now.throttle - ref.throttle) > limit))
        if moved:
            self._override_ref = None
        return moved

    def _on_param_change(self, name: str, value: float) -> None:
        if name in PARAM_NAMES:
            self.config = ManualConfig.from_params(self._params)
