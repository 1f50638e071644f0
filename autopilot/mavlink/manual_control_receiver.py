"""MANUAL_CONTROL (#69) at the interface: read as PX4's MAVLink receiver reads it and handed to the
commander (note_manual_control), whatever the mode.

PX4 v1.14 (mavlink_receiver.cpp handle_message_manual_control): a message whose `target` is neither
0 nor this system is ignored; pitch = x / 1000, roll = y / 1000, yaw = r / 1000 and, "for backwards
compatibility", throttle = z / 1000 * 2 - 1 (z in [0, 1000], 500 centred); its consumers clamp
every axis to [-1, 1] (math::constrain in Sticks and the controllers). Here the clamp happens at
the edge, counted. The MAVLink message definition says INT16_MAX marks an axis as not used: such an
axis reads as centred (PX4 reads 32.767 and clamps it to full deflection; a centred stick is the safe
reading). The buttons are kept with the sticks and not acted on (PX4 maps them to switches only
for an RC source). The MAVLink 2 extensions (buttons2, enabled_extensions, s, t, aux1..6; QGroundControl
fills them from a real joystick) are not flown: PX4 ignores buttons2, s and t and copies aux1..6 only
for RC_MAP_AUX* outputs, which this stack does not have.

Dropped, changing nothing, counted by category (`stats()`), logged at most once per category per
interval: another system's message (`other_system`), every message while the RC signal failure is
injected (`rc_signal_failure`, faults/injection.py), and what COM_RC_IN_MODE does not take
(`not_taken`: 0 RC only, 4 disabled, or another source keeping the signal).
"""
from __future__ import annotations

import logging

from autopilot.commander.manual_signal import ManualSticks
from autopilot.faults.injection import OFF, RC_SIGNAL
from contract.rate_limited_log import RateLimitedLog

MESSAGE = "MANUAL_CONTROL"
HANDLED = (MESSAGE,)
AXIS_NOT_USED = 32767            # INT16_MAX (MAVLink common.xml MANUAL_CONTROL)
AXIS_RANGE = 1000                # x, y, r in [-1000, 1000]; z in [0, 1000] for PX4

_log = logging.getLogger(__name__)


def sticks_from_manual_control(x: int, y: int, z: int, r: int, buttons: int = 0) -> tuple[ManualSticks, bool]:
    """The sticks of one MANUAL_CONTROL's fields and whether any axis was clamped into its range."""
    clamped = False

    def axis(value: int, low: int, high: int, centre: int) -> float:
        nonlocal clamped
        if value == AXIS_NOT_USED:
            value = centre
        elif not low <= value <= high:
            clamped = True
            value = min(high, max(low, value))
        return float(value)

    pitch = axis(x, -AXIS_RANGE, AXIS_RANGE, 0) / AXIS_RANGE
    roll = axis(y, -AXIS_RANGE, AXIS_RANGE, 0) / AXIS_RANGE
    yaw = axis(r, -AXIS_RANGE, AXIS_RANGE, 0) / AXIS_RANGE
    throttle = axis(z, 0, AXIS_RANGE, AXIS_RANGE // 2) / AXIS_RANGE * 2.0 - 1.0
    return ManualSticks(pitch=pitch, roll=roll, yaw=yaw, throttle=throttle, buttons=int(buttons) & 0xFFFF), clamped


class ManualControlReceiver:
    """Handles MANUAL_CONTROL for a MavlinkInterface (handle(msg, link))."""

    def __init__(self, app, system_id: int) -> None:
        self._app = app
        self._system_id = system_id
        self._log = RateLimitedLog(_log)
        self.accepted = 0
        self.clamped = 0
        self.dropped: dict[str, int] = {}

    def handle(self, msg, link) -> None:
        if msg.target not in (0, self._system_id):
            self._drop("other_system", "MANUAL_CONTROL for system %d ignored", msg.target)
            return
        if self._app.faults.kind(RC_SIGNAL) == OFF:
            self._drop("rc_signal_failure", "MANUAL_CONTROL dropped: RC signal failure injected")
            return
        sticks, clamped = sticks_from_manual_control(msg.x, msg.y, msg.z, msg.r, msg.buttons)
        if clamped:
            self.clamped += 1
            self._log.warning("clamped", "MANUAL_CONTROL axis out of range clamped (x %d, y %d, z %d, r %d)",
                              msg.x, msg.y, msg.z, msg.r)
        source = (link.name, msg.get_srcSystem(), msg.get_srcComponent())
        if not self._app.commander.note_manual_control(sticks, self._app.time_us(), source):
            self._drop("not_taken", "MANUAL_CONTROL from %s not taken (COM_RC_IN_MODE)", source)
            return
        self.accepted += 1

    def stats(self) -> dict[str, object]:
        return {"accepted": self.accepted, "clamped": self.clamped, "dropped": dict(self.dropped)}

    def _drop(self, category: str, text: str, *args) -> None:
        self.dropped[category] = self.dropped.get(category, 0) + 1
        self._log.warning(category, text, *args)
