"""Takeoff: hold xy, climb at MPC_TKO_SPEED to the takeoff altitude above home (a carrot from
where the vehicle is at the first armed update); `done` once within NAV_MC_ALT_RAD of it."""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import CARROT_LEAD_M, advance_1d, approach_speed_m_s
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

TAKEOFF = "takeoff"


class TakeoffTask:
    phase = TAKEOFF

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out
        self.done = False
        self._alt_m = math.nan          # above home
        self._started = False

    def start(self, alt_above_home_m: float) -> None:
        """Climb to alt_above_home_m; the climb starts from where the vehicle is at first armed update."""
        self.done = False
        self._alt_m = float(alt_above_home_m)
        self._started = False

    def fly(self, dt_s: float, cfg: CommanderConfig, pos_ned_m, yaw_rad: float, home_ned_m) -> Setpoint:
        track = self._track
        if not self._started:
            self._started = True
            track.target = [pos_ned_m[0], pos_ned_m[1], home_ned_m[2] - self._alt_m]
            track.carrot = [pos_ned_m[0], pos_ned_m[1], pos_ned_m[2]]
            track.yaw_rad = yaw_rad
        target_d = track.target[2]
        speed = approach_speed_m_s(cfg.mpc_tko_speed, track.carrot[2] - target_d, cfg.mpc_acc_down_max)
        carrot_d = advance_1d(track.carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
        track.carrot[2] = carrot_d
        ff_d = -speed if carrot_d > target_d else 0.0
        if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad:
            self.done = True
        return self._out.fill(track.target[0], track.target[1], carrot_d, 0.0, 0.0, ff_d, track.yaw_rad,
                              max_climb=cfg.mpc_tko_speed)
