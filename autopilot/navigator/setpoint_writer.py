"""The one reused Setpoint the navigator's tasks fill each update (no allocation per iteration)."""
from __future__ import annotations

import math

from autopilot.setpoint import Setpoint

NO_ACCELERATION = (math.nan, math.nan, math.nan)   # no acceleration feed-forward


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
        sp.acc_ned_m_s2[:] = math.nan
        sp.yaw_rad = math.nan
        sp.yawspeed_rad_s = math.nan
        sp.max_climb_m_s = sp.max_descent_m_s = sp.max_speed_xy_m_s = math.nan
        _clear_inner_loop(sp)
        self.vz_sp_down_m_s = math.nan
        return sp

    def fill(self, pn, pe, pd, vn, ve, vd, yaw_rad, max_climb=math.nan, max_descent=math.nan,
             max_xy=math.nan, acc_ned_m_s2=NO_ACCELERATION, yawspeed_rad_s=math.nan) -> Setpoint:
        """A position (NaN: free axis), a velocity (feed-forward), a yaw, the speed limits, an
        acceleration feed-forward (NED m/s^2) and a yaw-rate feed-forward (rad/s); NaN: none."""
        sp = self.setpoint
        sp.idle = False
        p, v, a = sp.pos_ned_m, sp.vel_ned_m_s, sp.acc_ned_m_s2
        p[0], p[1], p[2] = pn, pe, pd
        v[0], v[1], v[2] = vn, ve, vd
        a[0], a[1], a[2] = acc_ned_m_s2[0], acc_ned_m_s2[1], acc_ned_m_s2[2]
        sp.yaw_rad = yaw_rad
        sp.yawspeed_rad_s = yawspeed_rad_s
        sp.max_climb_m_s, sp.max_descent_m_s, sp.max_speed_xy_m_s = max_climb, max_descent, max_xy
        _clear_inner_loop(sp)
        # For the land detector: the commanded vertical speed (a velocity setpoint or the
        # feed-forward of a moving target; 0 when an altitude is held).
        self.vz_sp_down_m_s = vd
        return sp

    def fill_path(self, path_sp, yaw_rad: float, limits, yawspeed_rad_s: float = math.nan) -> Setpoint:
        """A smoothed path's position, velocity and acceleration (path_smoothing.PathSetpoint)
        with the vertical speed limits of its PathLimits; a yaw-rate feed-forward (NaN: none)."""
        p, v = path_sp.pos_ned_m, path_sp.vel_ned_m_s
        return self.fill(p[0], p[1], p[2], v[0], v[1], v[2], yaw_rad, max_climb=limits.control_climb_m_s,
                         max_descent=limits.control_descent_m_s, acc_ned_m_s2=path_sp.acc_ned_m_s2,
                         yawspeed_rad_s=yawspeed_rad_s)

    def fill_inner_loop(self, q_ned_frd, rate_frd_rad_s, thrust: float, yawspeed_rad_s: float = math.nan) -> Setpoint:
        """An attitude (q [w, x, y, z], NaN: none) or body-rate setpoint (FRD rad/s, NaN: none) with a
        collective thrust 0..1; yawspeed_rad_s is the attitude's yaw-rate feed-forward (NaN: none).
        The outer loops' fields are cleared; no vertical speed is commanded (land detector)."""
        sp = self.idle()
        sp.idle = False
        sp.q_ned_frd[:] = q_ned_frd
        sp.rate_frd_rad_s[:] = rate_frd_rad_s
        sp.thrust = thrust
        sp.yawspeed_rad_s = yawspeed_rad_s
        return sp


def _clear_inner_loop(sp: Setpoint) -> None:
    sp.q_ned_frd[:] = math.nan
    sp.rate_frd_rad_s[:] = math.nan
    sp.thrust = math.nan
