"""Return (AUTO.RTL): climb to the return altitude, fly to the destination (home or a rally
point, rally.py) at the cruise speed (MPC_XY_CRUISE unless DO_CHANGE_SPEED set another; the
navigator's cruise_speed_m_s), descend to RTL_DESCEND_ALT, wait RTL_LAND_DELAY, land there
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
    CARROT_LEAD_M, YAW_TOWARD_HOME_MIN_DIST_M, advance_1d, advance_2d, approach_speed_m_s, stopping_point,
)
from autopilot.navigator.land import LandTask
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
    def __init__(self, track: Track, out: SetpointWriter, land: LandTask) -> None:
        self._track = track
        self._out = out
        self._land = land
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
        self._dest = dest = (float(dest_ned_m[0]), float(dest_ned_m[1]), float(dest_ned_m[2]))
        sp = stopping_point(pos_ned_m, vel_ned_m_s)
        alt_m = dest[2] - pos_ned_m[2]
        dist_m = math.hypot(dest[0] - pos_ned_m[0], dest[1] - pos_ned_m[1])
        # Within RTL_MIN_DIST of the destination the vehicle returns at its current altitude.
        self._return_alt_m = alt_m if dist_m < cfg.rtl_min_dist else max(alt_m, cfg.rtl_return_alt)
        track.yaw_rad = yaw_rad
        track.carrot = [sp[0], sp[1], pos_ned_m[2]]
        track.target = [sp[0], sp[1], dest[2] - self._return_alt_m]
        if alt_m < self._return_alt_m - cfg.nav_mc_alt_rad:
            self.phase = RTL_CLIMB
        else:
            self._start_return(pos_ned_m, dest)

    def fly(self, t_us: int, dt_s: float, cfg: CommanderConfig, pos_ned_m, ground_contact: bool,
            maybe_landed: bool, cruise_speed_m_s: float) -> Setpoint:
        self._cruise_m_s = float(cruise_speed_m_s)
        if self.phase == RTL_LAND:
            return self._land.fly(cfg, pos_ned_m, self._dest, ground_contact, maybe_landed)
        return self._fly_phase(t_us, dt_s, cfg, pos_ned_m, self._dest)

    def _fly_phase(self, t_us: int, dt_s: float, cfg: CommanderConfig, pos_ned_m, dest_ned_m) -> Setpoint:
        track, out = self._track, self._out
        phase = self.phase
        if phase == RTL_CLIMB:
            target_d = track.target[2]
            speed = approach_speed_m_s(cfg.mpc_z_v_auto_up, track.carrot[2] - target_d)
            carrot_d = advance_1d(track.carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
            track.carrot[2] = carrot_d
            if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad:
                self._start_return(pos_ned_m, dest_ned_m)
                return self._fly_phase(t_us, 0.0, cfg, pos_ned_m, dest_ned_m)
            ff_d = -speed if carrot_d > target_d else 0.0
            return out.fill(track.target[0], track.target[1], carrot_d, 0.0, 0.0, ff_d, track.yaw_rad,
                            max_climb=cfg.mpc_z_v_auto_up)
        if phase == RTL_RETURN:
            carrot = track.carrot
            remaining_m = math.hypot(dest_ned_m[0] - carrot[0], dest_ned_m[1] - carrot[1])
            speed = approach_speed_m_s(self._cruise_m_s, remaining_m)
            cn, ce, vn, ve = advance_2d(carrot[0], carrot[1], dest_ned_m[0], dest_ned_m[1],
                                        speed, dt_s, pos_ned_m[0], pos_ned_m[1], CARROT_LEAD_M)
            carrot[0], carrot[1] = cn, ce
            dist_m = math.hypot(dest_ned_m[0] - pos_ned_m[0], dest_ned_m[1] - pos_ned_m[1])
            carrot_there = cn == dest_ned_m[0] and ce == dest_ned_m[1]
            if carrot_there and dist_m < cfg.nav_acc_rad:
                self._start_descend(t_us, cfg, dest_ned_m)
                return self._fly_phase(t_us, 0.0, cfg, pos_ned_m, dest_ned_m)
            return out.fill(cn, ce, track.target[2], vn, ve, 0.0, track.yaw_rad, max_xy=self._cruise_m_s)
        if phase == RTL_DESCEND:
            target_d = track.target[2]
            speed = approach_speed_m_s(cfg.mpc_z_v_auto_dn, target_d - track.carrot[2])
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

    def _start_return(self, pos_ned_m, dest_ned_m) -> None:
        track = self._track
        self.phase = RTL_RETURN
        track.carrot[0], track.carrot[1] = track.target[0], track.target[1]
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
