"""Reposition (PX4 MAV_CMD_DO_REPOSITION in Hold mode): fly to a point at the cruise speed (the
navigator's, which DO_CHANGE_SPEED changes on the way), climbing or descending to its altitude at MPC_Z_V_AUTO_UP / MPC_Z_V_AUTO_DN, then hold it
(`arrived`: the navigator switches to the hold task)."""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import YAW_TOWARD_HOME_MIN_DIST_M, advance_3d, stopping_point
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

REPOSITION = "reposition"


class RepositionTask:
    phase = REPOSITION

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out
        self._speed_m_s = math.nan
        self.arrived = False

    def start(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, target_ned_m, held_d_m: float) -> None:
        """Fly to target_ned_m (down NaN: keep held_d_m, the altitude held, or if NaN the current
        one). yaw_rad NaN: face the target when it is farther than YAW_TOWARD_HOME_MIN_DIST_M, else
        keep the heading."""
        track = self._track
        sp = stopping_point(pos_ned_m, vel_ned_m_s)
        if math.isfinite(target_ned_m[2]):
            target_d = float(target_ned_m[2])
        elif math.isfinite(held_d_m):
            target_d = held_d_m
        else:
            target_d = float(pos_ned_m[2])
        track.carrot = [sp[0], sp[1], float(pos_ned_m[2])]
        track.target = [float(target_ned_m[0]), float(target_ned_m[1]), target_d]
        self.arrived = False
        if math.isfinite(yaw_rad):
            track.yaw_rad = float(yaw_rad)
        else:
            dn, de = track.target[0] - pos_ned_m[0], track.target[1] - pos_ned_m[1]
            track.yaw_rad = math.atan2(de, dn) if math.hypot(dn, de) > YAW_TOWARD_HOME_MIN_DIST_M else yaw_rad

    def fly(self, dt_s: float, cfg: CommanderConfig, pos_ned_m, yaw_rad: float, speed_m_s: float) -> Setpoint:
        """speed_m_s: the horizontal cruise speed now (the navigator's)."""
        self._speed_m_s = float(speed_m_s)
        track, out = self._track, self._out
        t, c = track.target, track.carrot
        vn, ve, vd = advance_3d(c, t, self._speed_m_s, cfg.mpc_z_v_auto_up, cfg.mpc_z_v_auto_dn, dt_s, pos_ned_m)
        cn, ce, cd = c
        if cn == t[0] and ce == t[1] and cd == t[2]:
            self.arrived = True       # hold the target from here
            track.target = [float(x) for x in t]
            track.yaw_rad = track.yaw_rad if math.isfinite(track.yaw_rad) else yaw_rad
            return out.fill(t[0], t[1], t[2], 0.0, 0.0, 0.0, track.yaw_rad)
        return out.fill(cn, ce, cd, vn, ve, vd, track.yaw_rad, max_climb=cfg.mpc_z_v_auto_up,
                        max_descent=cfg.mpc_z_v_auto_dn, max_xy=self._speed_m_s)
