"""Reposition (PX4 MAV_CMD_DO_REPOSITION in Hold mode): fly to a point on a smooth, jerk-limited
path (path_smoothing.py) at the cruise speed (the navigator's, which DO_CHANGE_SPEED changes on
the way), climbing or descending to its altitude at
MPC_Z_V_AUTO_UP / MPC_Z_V_AUTO_DN, stopping there, then hold it (`arrived`: the navigator
switches to the hold task once the path has come to rest at the point)."""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import YAW_TOWARD_HOME_MIN_DIST_M
from autopilot.navigator.path_smoothing import PathLimits, PathSmoother
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

REPOSITION = "reposition"


class RepositionTask:
    phase = REPOSITION

    def __init__(self, track: Track, out: SetpointWriter, cfg: CommanderConfig) -> None:
        self._track = track
        self._out = out
        self._path = PathSmoother(PathLimits.from_config(cfg))
        self._start_ned_m = [math.nan] * 3
        self._speed_m_s = math.nan
        self.arrived = False

    def start(self, cfg: CommanderConfig, pos_ned_m, vel_ned_m_s, yaw_rad: float, target_ned_m,
              held_d_m: float, continuing: bool) -> None:
        """Fly to target_ned_m (down NaN: keep held_d_m, the altitude held, or if NaN the current
        one). continuing: a reposition is being flown, its path goes on
        from where it is; otherwise the path starts at the vehicle's position and velocity.
        yaw_rad NaN: face the target when it is farther than YAW_TOWARD_HOME_MIN_DIST_M, else keep
        the heading."""
        track = self._track
        if math.isfinite(target_ned_m[2]):
            target_d = float(target_ned_m[2])
        elif math.isfinite(held_d_m):
            target_d = held_d_m
        else:
            target_d = float(pos_ned_m[2])
        self._path.apply_config(cfg)
        if not continuing:
            self._path.reset(pos_ned_m, vel_ned_m_s)
        self._start_ned_m = list(self._path.setpoint.pos_ned_m)
        track.target = [float(target_ned_m[0]), float(target_ned_m[1]), target_d]
        self.arrived = False
        if math.isfinite(yaw_rad):
            track.yaw_rad = float(yaw_rad)
        else:
            dn, de = track.target[0] - pos_ned_m[0], track.target[1] - pos_ned_m[1]
            track.yaw_rad = math.atan2(de, dn) if math.hypot(dn, de) > YAW_TOWARD_HOME_MIN_DIST_M else yaw_rad

    def fly(self, dt_s: float, cfg: CommanderConfig, pos_ned_m, yaw_rad: float, speed_m_s: float) -> Setpoint:
        """speed_m_s: the horizontal cruise speed now (the navigator's, which DO_CHANGE_SPEED changes)."""
        self._speed_m_s = float(speed_m_s)
        track, out, path = self._track, self._out, self._path
        path.apply_config(cfg)
        t = track.target
        sp = path.update(dt_s, pos_ned_m, self._start_ned_m, t, None, self._speed_m_s, cfg.nav_acc_rad)
        if path.at_rest_at(t):
            self.arrived = True       # hold the target from here
            track.yaw_rad = track.yaw_rad if math.isfinite(track.yaw_rad) else yaw_rad
            return out.fill(t[0], t[1], t[2], 0.0, 0.0, 0.0, track.yaw_rad)
        return out.fill_path(sp, track.yaw_rad, path.limits)
