"""The one reused Setpoint the navigator's tasks fill each update (no allocation per iteration)."""
from __future__ import annotations

import math

from autopilot.setpoint import Setpoint


class SetpointWriter:
    """Fills .setpoint; remembers the commanded vertical speed for the land detector."""

    def __init__(self) -> None:
        self.setpoint = Setpoint.on_ground_idle()
        self.vz_sp_down_m_s = math.nan

    def idle(self) -> Setpoint:
        """Motors at idle (on the ground, or thrust cut at ground contact)."""
        sp = self.setpoint
        sp.idle = True
        sp.pos_ned_m[:] = math.nan
        sp.vel_ned_m_s[:] = math.nan
        sp.yaw_rad = math.nan
        sp.max_climb_m_s = sp.max_descent_m_s = sp.max_speed_xy_m_s = math.nan
        self.vz_sp_down_m_s = math.nan
        return sp

    def fill(self, pn, pe, pd, vn, ve, vd, yaw_rad, max_climb=math.nan, max_descent=math.nan,
             max_xy=math.nan) -> Setpoint:
        """A position (NaN: free axis), a velocity (feed-forward), a yaw and the speed limits."""
        sp = self.setpoint
        sp.idle = False
        p, v = sp.pos_ned_m, sp.vel_ned_m_s
        p[0], p[1], p[2] = pn, pe, pd
        v[0], v[1], v[2] = vn, ve, vd
        sp.yaw_rad = yaw_rad
        sp.max_climb_m_s, sp.max_descent_m_s, sp.max_speed_xy_m_s = max_climb, max_descent, max_xy
        # For the land detector: the commanded vertical speed (a velocity setpoint or the
        # feed-forward of a moving target; 0 when an altitude is held).
        self.vz_sp_down_m_s = vd
        return sp
