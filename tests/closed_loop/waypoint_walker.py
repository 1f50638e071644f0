"""A tiny waypoint walker for the closed-loop path tests: it hands the navigator's PathSmoother
the leg being flown and moves on to the next waypoint once the vehicle is within the acceptance
radius horizontally and NAV_MC_ALT_RAD vertically (PX4 src/modules/navigator/mission_block.cpp
MissionBlock::is_mission_item_reached_or_completed: dist_xy and dist_z within both radii). Positions are local NED (m) in the
estimator's frame; it runs at the navigator's rate (50 Hz of sim time)."""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.path_smoothing import PathLimits, PathSmoother
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.setpoint import Setpoint


class WaypointWalker:
    """Flies waypoints in order at speed_m_s; `reached_t_s[i]` is when waypoint i was reported reached."""

    def __init__(self, cfg: CommanderConfig, waypoints_ned_m, speed_m_s: float, acceptance_radius_m: float) -> None:
        self._cfg = cfg
        self.waypoints = [tuple(float(x) for x in w) for w in waypoints_ned_m]
        self.speed_m_s = speed_m_s
        self.acceptance_radius_m = acceptance_radius_m
        self.smoother = PathSmoother(PathLimits.from_config(cfg))
        self._out = SetpointWriter()
        self._index = 0
        self._previous = (math.nan,) * 3
        self._yaw_rad = math.nan
        self._t_last_s = math.nan
        self.reached_t_s: list[float] = []

    @property
    def done(self) -> bool:
        return len(self.reached_t_s) == len(self.waypoints)

    @property
    def index(self) -> int:
        """The waypoint being flown to."""
        return self._index

    def start(self, t_s: float, pos_ned_m, vel_ned_m_s, yaw_rad: float) -> None:
        """Fly from where the vehicle is (the first leg starts there), holding this heading."""
        self.smoother.reset(pos_ned_m, vel_ned_m_s)
        self._previous = tuple(float(x) for x in pos_ned_m)
        self._yaw_rad = yaw_rad
        self._t_last_s = t_s

    def update(self, t_s: float, pos_ned_m) -> Setpoint:
        """One navigator step: note a reached waypoint, move the trajectory on, fill the setpoint."""
        dt_s = t_s - self._t_last_s
        self._t_last_s = t_s
        last = len(self.waypoints) - 1
        if not self.done and self._is_reached(pos_ned_m, self.waypoints[self._index]):
            self.reached_t_s.append(t_s)
            if self._index < last:
                self._previous = self.waypoints[self._index]
                self._index += 1
        target = self.waypoints[self._index]
        after = self.waypoints[self._index + 1] if self._index < last else None
        sp = self.smoother.update(dt_s, pos_ned_m, self._previous, target, after, self.speed_m_s,
                                  self.acceptance_radius_m)
        return self._out.fill_path(sp, self._yaw_rad, self.smoother.limits)

    def _is_reached(self, pos_ned_m, waypoint) -> bool:
        horizontal = math.hypot(pos_ned_m[0] - waypoint[0], pos_ned_m[1] - waypoint[1])
        return horizontal <= self.acceptance_radius_m and abs(pos_ned_m[2] - waypoint[2]) <= self._cfg.nav_mc_alt_rad
