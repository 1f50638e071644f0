"""Hold (AUTO.LOITER, RC-less POSCTL): hold the stopping point reached when the task started, or
a given point (after a takeoff, PX4 holds the takeoff point). Idle once landed."""
from __future__ import annotations

import math

from autopilot.navigator.carrot import stopping_point
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

HOLD = "hold"


class HoldTask:
    phase = HOLD

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out

    def start(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, decel_m_s2: float) -> None:
        """Hold where the vehicle comes to rest from its current motion braking at decel_m_s2
        (MPC_ACC_HOR)."""
        self._track.target = list(stopping_point(pos_ned_m, vel_ned_m_s, decel_m_s2))
        self._track.yaw_rad = yaw_rad

    def start_at(self, target_ned_m, yaw_rad: float) -> None:
        """Hold a given point."""
        self._track.target = [float(x) for x in target_ned_m]
        self._track.yaw_rad = yaw_rad

    def fly(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, landed: bool, decel_m_s2: float) -> Setpoint:
        if landed:
            return self._out.idle()
        track = self._track
        t = track.target
        if not (math.isfinite(t[0]) and math.isfinite(t[2])):
            # Hold started without a position (e.g. at boot): hold where the vehicle stops now.
            track.target = t = list(stopping_point(pos_ned_m, vel_ned_m_s, decel_m_s2))
            track.yaw_rad = yaw_rad if math.isnan(track.yaw_rad) else track.yaw_rad
        return self._out.fill(t[0], t[1], t[2], 0.0, 0.0, 0.0, track.yaw_rad)
