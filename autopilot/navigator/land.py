"""Land: hold xy, descend at MPC_Z_V_AUTO_DN above MPC_LAND_ALT1, blending to MPC_LAND_SPEED at
MPC_LAND_ALT2 and below (heights above home); idle once the land detector reports ground contact
(PX4 v1.10 cuts thrust there to see whether the vehicle is landed)."""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import stopping_point
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

LAND = "land"


def land_descent_speed_m_s(height_above_home_m: float, cfg: CommanderConfig) -> float:
    """Descent speed for a landing at a height above home (PX4 MPC_LAND_ALT1/ALT2 profile)."""
    fast, slow = cfg.mpc_z_v_auto_dn, cfg.mpc_land_speed
    if not math.isfinite(height_above_home_m):
        return slow
    alt1, alt2 = cfg.mpc_land_alt1, cfg.mpc_land_alt2
    if height_above_home_m <= alt2 or alt1 <= alt2:
        return slow if height_above_home_m <= alt2 else fast
    if height_above_home_m >= alt1:
        return fast
    frac = (height_above_home_m - alt2) / (alt1 - alt2)
    return slow + frac * (fast - slow)


class LandTask:
    phase = LAND

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out

    def start(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, decel_m_s2: float) -> None:
        """Land below the stopping point of the current motion (braking at decel_m_s2, MPC_ACC_HOR)."""
        sp = stopping_point(pos_ned_m, vel_ned_m_s, decel_m_s2)
        self._track.target = [sp[0], sp[1], math.nan]
        self._track.yaw_rad = yaw_rad

    def start_at(self, north_m: float, east_m: float) -> None:
        """Land at a given point (a Return lands at home), keeping the yaw held."""
        self._track.target = [north_m, east_m, math.nan]

    def fly(self, cfg: CommanderConfig, pos_ned_m, home_ned_m, ground_contact: bool,
            maybe_landed: bool) -> Setpoint:
        if ground_contact or maybe_landed:
            # PX4 v1.10 limit_thrust_during_landing: thrust off at ground contact, "this will help
            # to decide if we are actually landed or not"; a false contact in the air drops
            # ground contact at once (vertical movement) and the descent resumes.
            return self._out.idle()
        height_m = home_ned_m[2] - pos_ned_m[2]
        vz = land_descent_speed_m_s(height_m, cfg)
        t = self._track.target
        return self._out.fill(t[0], t[1], math.nan, 0.0, 0.0, vz, self._track.yaw_rad, max_descent=vz)
