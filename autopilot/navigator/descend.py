"""Descend (PX4 NAVIGATION_STATE_DESCEND): the landing flown without a horizontal position, after
a position loss. Facts from PX4 src/modules/flight_mode_manager/tasks/Descend/FlightTaskDescend.cpp:

- level: no horizontal position or velocity control, the horizontal acceleration setpoint is 0
  (the vehicle stays level "to minimize horizontal drift"), the heading is held;
- down at MPC_LAND_SPEED (m/s) while the vertical velocity estimate is valid (the baro and the
  accelerometer keep it), else a constant downward acceleration (PX4: 0.15 m/s^2 on top of the
  hover thrust, a "crash landing");
- as Land does here (land.py), the thrust goes to idle at ground contact, and the land detector
  and COM_DISARM_LAND disarm the vehicle (PX4 disarms after any landing).
Local NED m, m/s, m/s^2.
"""
from __future__ import annotations

import math

from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

DESCEND = "descend"
NO_VELOCITY_DESCENT_ACC_M_S2 = 0.15   # down, PX4 FlightTaskDescend without a vertical velocity estimate


class DescendTask:
    phase = DESCEND

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out

    def start(self, yaw_rad: float) -> None:
        """Descend from where the vehicle is, holding yaw_rad (NaN: the current heading)."""
        self._track.target = [math.nan, math.nan, math.nan]
        self._track.yaw_rad = yaw_rad

    def fly(self, land_speed_m_s: float, vel_down_m_s: float, ground_contact: bool, maybe_landed: bool) -> Setpoint:
        if ground_contact or maybe_landed:
            return self._out.idle()
        yaw = self._track.yaw_rad
        if math.isfinite(vel_down_m_s):
            return self._out.fill(math.nan, math.nan, math.nan, math.nan, math.nan, land_speed_m_s, yaw,
                                  max_descent=land_speed_m_s, acc_ned_m_s2=(0.0, 0.0, math.nan))
        return self._out.fill(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, yaw,
                              acc_ned_m_s2=(0.0, 0.0, NO_VELOCITY_DESCENT_ACC_M_S2))
