"""The offboard setpoint messages at the interface: SET_POSITION_TARGET_LOCAL_NED, _GLOBAL_INT and
SET_ATTITUDE_TARGET decoded with the vehicle's state (offboard_messages.py) and handed to the
commander (note_offboard_setpoint), whatever the mode, as PX4 publishes offboard_control_mode for
every valid one (the stream is what lets OFFBOARD be entered). The interface has checked their
target system and component (0 or ours) as for every message.

A rejected message changes nothing; it is counted by category (`stats()`), logged and, for the
refusals PX4 announces (mavlink_log_critical) as CRITICAL and for this stack's own checks as
WARNING, sent as STATUSTEXT, each at most once per category per REPORT_INTERVAL_US of simulation
time (a companion streams at 20-50 Hz: PX4 would repeat its text that often). PX4's silent
drops (no home, no terrain estimate, no global position, nothing set) are logged and counted only
(Rejected.statustext None).
"""
from __future__ import annotations

import logging
import math

from autopilot.mavlink.offboard_messages import (
    ATTITUDE, GLOBAL_INT, LOCAL_NED, Rejected, from_attitude_target, from_global_int, from_local_ned, thrust_body_of,
)
from contract.rate_limited_log import LOG_INTERVAL_S, RateLimitedLog

HANDLED = (LOCAL_NED, GLOBAL_INT, ATTITUDE)
REPORT_INTERVAL_US = int(LOG_INTERVAL_S * 1e6)   # one STATUSTEXT per rejection category per 5 s of sim time

_log = logging.getLogger(__name__)


class OffboardReceiver:
    """Handles the three setpoint messages for a MavlinkInterface (handle(msg, link))."""

    def __init__(self, app) -> None:
        self._app = app
        self._log = RateLimitedLog(_log)
        self._reports = RateLimitedLog(_log, REPORT_INTERVAL_US * 1e-6, clock=lambda: app.time_us() * 1e-6)
        self.accepted = 0
        self.rejected: dict[str, int] = {}

    def handle(self, msg, link) -> None:
        result = self._decode(msg)
        if isinstance(result, Rejected):
            self._reject(result)
            return
        self._app.commander.note_offboard_setpoint(result, self._app.time_us())
        self.accepted += 1

    def stats(self) -> dict[str, object]:
        return {"accepted": self.accepted, "rejected": dict(self.rejected)}

    def _decode(self, msg):
        app = self._app
        est = app.core.state
        kind = msg.get_type()
        if kind == LOCAL_NED:
            return from_local_ned(msg, est.yaw_rad, est.q_ned_frd)
        if kind == GLOBAL_INT:
            home = app.commander.status.home
            return from_global_int(msg, est.origin, home.alt_m if home is not None else math.nan)
        return from_attitude_target(msg, thrust_body_of(msg))

    def _reject(self, rejected: Rejected) -> None:
        self.rejected[rejected.category] = self.rejected.get(rejected.category, 0) + 1
        self._log.warning(rejected.category, "offboard setpoint ignored: %s", rejected.text)
        if rejected.statustext is not None and self._reports.allow(rejected.category):
            self._app.events.emit(rejected.statustext, rejected.text, "refusal")
