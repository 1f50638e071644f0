"""Return (AUTO.RTL): climb to the return altitude, fly to the destination (home or a rally
point, rally.py) at the cruise speed (MPC_XY_CRUISE unless DO_CHANGE_SPEED set another; the
navigator's cruise_speed_m_s) on a smooth, jerk-limited path (path_smoothing.py), descend to RTL_DESCEND_ALT, wait RTL_LAND_DELAY, land there
(the land task).

Phases: rtl_climb -> rtl_return -> rtl_descend -> rtl_loiter -> rtl_land; a phase whose goal is
already met is passed in the same update. Heights are above the destination (PX4 rtl.cpp
computeReturnAltitude: RTL_RETURN_ALT above the destination; rtl_direct.cpp: the loiter altitude
is RTL_DESCEND_ALT above it). Within RTL_MIN_DIST of the destination the vehicle returns at its
current altitude.
"""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import (
    CARROT_LEAD_M, YAW_TOWARD_HOME_MIN_DIST_M, advance_1d, approach_speed_m_s, stopping_point,
)
from autopilot.navigator.land import LandTask
from autopilot.navigator.path_smoothing import PathLimits, PathSmoother
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

RTL_CLIMB = "rtl_climb"
RTL_RETURN = "rtl_return"
RTL_DESCEND = "rtl_descend"
RTL_LOITER = "rtl_loiter"
RTL_LAND = "rtl_land"
RTL_PHASES = (RTL_CLIMB, RTL_RETURN, RTL_DESCEND, RTL_LOITER, RTL_LAND)


class RtlTask:
    def __init__(self, track: Track, out: SetpointWriter, land: LandTask, cfg: CommanderConfig) -> None:
        self._track = track
        self._out = out
        self._land = land
        self._path = PathSmoother(PathLimits.from_config(cfg))
        self._return_from_ned_m = [math.nan] * 3
        self.phase = RTL_CLIMB
        self._return_alt_m = math.nan   # above the destination
        self._loiter_until_us = -1
        self._dest = (math.nan, math.nan, math.nan)   # where it returns to, NED m
        self._cruise_m_s = math.nan     # horizontal speed to it, m/s (the navigator's, each update)

    @property
    def destination_ned_m(self) -> tuple[float, float, float]:
        return self._dest

    def start(self, cfg: CommanderConfig, pos_ned_m, vel_ned_m_s, yaw_rad: float, dest_ned_m) -> None:
        track = self._track
        self._dest = dest_ned_m = (float(dest_ned_m[0]), float(dest_ned_m[1]), float(dest_ned_m[2]))
        self._path.apply_config(cfg)
        sp = stopping_point(pos_ned_m, vel_ned_m_s, cfg.mpc_acc_hor)
        alt_m = dest_ned_m[2] - pos_ned_m[2]
        dist_m = math.hypot(dest_ned_m[0] - pos_ned_m[0], dest_ned_m[1] - pos_ned_m[1])
        # Within RTL_MIN_DIST of the destination the vehicle returns at its current altitude.
        self._return_alt_m = alt_m if dist_m < cfg.rtl_min_dist else max(alt_m, cfg.rtl_return_alt)
        track.yaw_rad = yaw_rad
        track.carrot = [sp[0], sp[1], pos_ned_m[2]]
        track.target = [sp[0], sp[1], dest_ned_m[2] - self._return_alt_m]
        if alt_m < self._return_alt_m - cfg.nav_mc_alt_rad:
            self.phase = RTL_CLIMB
        else:   # the path there starts from the vehicle's own motion
            self._start_return(pos_ned_m, dest_ned_m, pos_ned_m, vel_ned_m_s)

    def fly(self, t_us: int, dt_s: float, cfg: CommanderConfig, pos_ned_m, ground_contact: bool,
            maybe_landed: bool, cruise_speed_m_s: float) -> Setpoint:
        self._cruise_m_s = float(cruise_speed_m_s)
        if self.phase == RTL_LAND:
            return self._land.fly(cfg, pos_ned_m, self._dest, ground_contact, maybe_landed)
        return self._fly_phase(t_us, dt_s, cfg, pos_ned_m, self._dest)

    def _fly_phase(self, t_us: int, dt_s: float, cfg: CommanderConfig, pos_ned_m, dest_ned_m) -> Setpoint:
        track, out = self._track, self._out
        phase = self.phase
        self._path.apply_config(cfg)
        if phase == RTL_CLIMB:
            target_d = track.target[2]
            speed = approach_speed_m_s(cfg.mpc_z_v_auto_up, track.carrot[2] - target_d, cfg.mpc_acc_down_max)
            carrot_d = advance_1d(track.carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
            track.carrot[2] = carrot_d
            ff_d = -speed if carrot_d > target_d else 0.0
            # the path there starts from the climb's setpoint once it has come to rest at the return
            # altitude: a path handed a climbing start would overshoot it (no jerk left to stop in time)
            if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad and carrot_d == target_d:
                self._start_return(pos_ned_m, dest_ned_m, (track.target[0], track.target[1], carrot_d),
                                   (0.0, 0.0, ff_d))
                return self._fly_phase(t_us, 0.0, cfg, pos_ned_m, dest_ned_m)
            return out.fill(track.target[0], track.target[1], carrot_d, 0.0, 0.0, ff_d, track.yaw_rad,
                            max_climb=cfg.mpc_z_v_auto_up)
        if phase == RTL_RETURN:
            above_dest = (dest_ned_m[0], dest_ned_m[1], track.target[2])
            path_sp = self._path.update(dt_s, pos_ned_m, self._return_from_ned_m, above_dest, None,
                                        self._cruise_m_s, cfg.nav_acc_rad)
            dist_m = math.hypot(dest_ned_m[0] - pos_ned_m[0], dest_ned_m[1] - pos_ned_m[1])
            if self._path.at_rest_at(above_dest) and dist_m < cfg.nav_acc_rad:
                self._start_descend(t_us, cfg, dest_ned_m)
                return self._fly_phase(t_us, 0.0, cfg, pos_ned_m, dest_ned_m)
            return out.fill_path(path_sp, track.yaw_rad, self._path.limits)
        if phase == RTL_DESCEND:
            target_d = track.target[2]
            speed = approach_speed_m_s(cfg.mpc_z_v_auto_dn, target_d - track.carrot[2], cfg.mpc_acc_up_max)
            carrot_d = advance_1d(track.carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
            track.carrot[2] = carrot_d
            if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad:
                self._start_loiter(t_us, cfg)
                return self._fly_phase(t_us, 0.0, cfg, pos_ned_m, dest_ned_m)
            ff_d = speed if carrot_d < target_d else 0.0
            return out.fill(dest_ned_m[0], dest_ned_m[1], carrot_d, 0.0, 0.0, ff_d, track.yaw_rad,
                            max_descent=cfg.mpc_z_v_auto_dn)
        # RTL_LOITER
        if self._loiter_until_us >= 0 and t_us >= self._loiter_until_us:
            self.phase = RTL_LAND
            self._land.start_at(dest_ned_m[0], dest_ned_m[1])
            return self._land.fly(cfg, pos_ned_m, dest_ned_m, False, False)
        return out.fill(dest_ned_m[0], dest_ned_m[1], track.target[2], 0.0, 0.0, 0.0, track.yaw_rad)

    def _start_return(self, pos_ned_m, dest_ned_m, path_pos_ned_m, path_vel_ned_m_s) -> None:
        """Fly to the destination on a path starting at path_pos with path_vel (NED m, m/s)."""
        track = self._track
        self.phase = RTL_RETURN
        self._path.reset(path_pos_ned_m, path_vel_ned_m_s)
        self._return_from_ned_m = [float(x) for x in path_pos_ned_m]
        dn, de = dest_ned_m[0] - pos_ned_m[0], dest_ned_m[1] - pos_ned_m[1]
        if math.hypot(dn, de) > YAW_TOWARD_HOME_MIN_DIST_M:
            track.yaw_rad = math.atan2(de, dn)

    def _start_descend(self, t_us: int, cfg: CommanderConfig, dest_ned_m) -> None:
        track = self._track
        descend_d = dest_ned_m[2] - cfg.rtl_descend_alt
        track.carrot[2] = track.target[2]
        if track.target[2] < descend_d - cfg.nav_mc_alt_rad:
            self.phase = RTL_DESCEND
            track.target[2] = descend_d
        else:
            self._start_loiter(t_us, cfg)

    def _start_loiter(self, t_us: int, cfg: CommanderConfig) -> None:
        self.phase = RTL_LOITER
        delay_s = cfg.rtl_land_delay
        self._loiter_until_us = -1 if delay_s < 0 else t_us + int(round(delay_s * 1e6))
