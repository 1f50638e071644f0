"""Navigator: the setpoint each flight task flies, one update per iteration (pure logic, sim time).

Tasks, started by the commander on mode entry (one module each):
- idle        armed or not, on the ground: motors at idle (Setpoint.idle).
- hold        hold.py: the stopping point reached when the task started (AUTO.LOITER, RC-less POSCTL).
- takeoff     takeoff.py: climb to the takeoff altitude above home; `takeoff_done` near it.
- land        land.py: descend (PX4 MPC_LAND_ALT1/ALT2 profile), idle at ground contact.
- descend     descend.py: level, down at MPC_LAND_SPEED without a horizontal position (PX4 Descend).
- rtl         rtl.py: climb, fly home (or to the closest rally point, rally.py), descend, wait, land.
- reposition  reposition.py: fly to a point, then hold it.
- mission     mission.py: the uploaded mission, item by item (AUTO.MISSION).
- orbit       orbit.py: fly a circle around a centre (POSCTL.ORBIT, MAV_CMD_DO_ORBIT).
- offboard    offboard.py: the setpoints a companion computer streams (OFFBOARD), as PX4 flies them.
- manual      manual.py: the sticks (POSCTL with a joystick, ALTCTL, STABILIZED / MANUAL, ACRO).

The auto tasks' horizontal speed is `cruise_speed_m_s` (cruise_speed.py): MPC_XY_CRUISE unless
DO_CHANGE_SPEED (`set_cruise_speed`) or a reposition's speed set another.

Flights to a point (a reposition, Return's leg home) follow smooth, jerk- and
acceleration-limited paths (path_smoothing.py) with velocity and acceleration feed-forward; the
vertical tasks (takeoff, Return's climb and descent) lead the vehicle with moving targets
("carrots", carrot.py) that carry a velocity feed-forward, slow down to stop at their target and
never run far ahead of the vehicle. All positions are local NED (m) from the
estimator's origin; heights "above home" are -(pos_d - home_d). Without a position estimate the
vehicle idles on the ground and stops moving in the air.
"""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import stopping_point
from autopilot.navigator.cruise_speed import is_default_request
from autopilot.navigator.descend import DESCEND, DescendTask
from autopilot.navigator.hold import HOLD, HoldTask
from autopilot.navigator.land import LAND, LandTask
from autopilot.navigator.manual import ManualTask
from autopilot.navigator.mission import MISSION_LAND, MissionTask
from autopilot.navigator.offboard import OffboardTask
from autopilot.navigator.path_smoothing import PathLimits, PathSmoother
from autopilot.navigator.orbit import OrbitShape, OrbitTask
from autopilot.navigator.rally import NO_RALLY_POINTS, RallyPoints, ReturnDestination, return_destination
from autopilot.navigator.reposition import REPOSITION, RepositionTask
from autopilot.navigator.rtl import RTL_LAND, RTL_PHASES, RtlTask
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.takeoff import TAKEOFF, TakeoffTask
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

IDLE = "idle"
MAX_DT_S = 0.1                 # a carrot never moves by more than this much time per update, s

_LANDING_PHASES = (LAND, RTL_LAND, MISSION_LAND, DESCEND)
# Tasks whose fixed target is the point a reposition without a location keeps (PX4 keeps the
# current position setpoint's latitude and longitude).
_HELD_POINT_PHASES = (HOLD, REPOSITION, TAKEOFF)


class Navigator:
    """Holds the current task and fills one reused Setpoint per update."""

    def __init__(self, config: CommanderConfig | None = None) -> None:
        self._cfg = config if config is not None else CommanderConfig.defaults()
        self._out = SetpointWriter()
        self._track = Track()
        self._hold = HoldTask(self._track, self._out)
        self._takeoff = TakeoffTask(self._track, self._out)
        self._land = LandTask(self._track, self._out)
        self._rtl = RtlTask(self._track, self._out, self._land, self._cfg)
        self._reposition = RepositionTask(self._track, self._out, self._cfg)
        self._mission = MissionTask(self._track, self._out, self._takeoff, self._land,
                                    PathSmoother(PathLimits.from_config(self._cfg)))
        self._orbit = OrbitTask(self._track, self._out)
        self._offboard = OffboardTask(self._track, self._out)
        self._descend = DescendTask(self._track, self._out)
        self._manual = ManualTask(self._track, self._out)
        self._task = None              # None: idle
        self._cruise_override_m_s = math.nan   # NaN: MPC_XY_CRUISE
        self._t_us = -1
        self._rally = NO_RALLY_POINTS

    # ------------------------------------------------------------------ configuration and state
    def apply_config(self, config: CommanderConfig) -> None:
        self._cfg = config

    def set_rally_points(self, rally: RallyPoints) -> None:
        """The rally points a Return may go to (rally.py), in the local frame."""
        self._rally = rally

    @property
    def setpoint(self) -> Setpoint:
        return self._out.setpoint

    @property
    def phase(self) -> str:
        """The task, or the Return's phase ("idle", "hold", "takeoff", "land", "rtl_climb", ...)."""
        return IDLE if self._task is None else self._task.phase

    @property
    def takeoff_done(self) -> bool:
        return self._takeoff.done

    @property
    def is_landing(self) -> bool:
        return self.phase in _LANDING_PHASES

    @property
    def is_rtl(self) -> bool:
        return self.phase in RTL_PHASES

    @property
    def in_mission(self) -> bool:
        return self._task is self._mission

    @property
    def mission(self) -> MissionTask:
        """The mission task (its `requests` are for the commander, its `finished` says the end)."""
        return self._mission

    @property
    def target_ned_m(self) -> tuple[float, float, float]:
        """The task's fixed target (hold point, takeoff point, Return altitude point), NED m."""
        t = self._track.target
        return (t[0], t[1], t[2])

    @property
    def cruise_speed_m_s(self) -> float:
        """Horizontal speed of the auto tasks (m/s): set by DO_CHANGE_SPEED or a reposition's
        speed, else MPC_XY_CRUISE."""
        s = self._cruise_override_m_s
        return s if s == s else self._cfg.mpc_xy_cruise

    @property
    def orbit_shape(self) -> OrbitShape | None:
        """The orbit flown, None when not orbiting."""
        return self._orbit.shape if self._task is self._orbit else None

    @property
    def orbit_centre_ned_m(self) -> tuple[float, float, float] | None:
        """The orbit's centre (local NED m), None when not orbiting."""
        if self._task is not self._orbit:
            return None
        c = self._orbit.centre_ned_m
        return (c[0], c[1], c[2])

    @property
    def vz_setpoint_down_m_s(self) -> float:
        """Commanded vertical speed (down positive) of the last update; NaN when idle."""
        return self._out.vz_sp_down_m_s

    # ------------------------------------------------------------------ speed
    def set_cruise_speed(self, speed_m_s: float) -> None:
        """The auto tasks fly at speed_m_s (m/s, > 0) from now on; NaN, -1 or 0: MPC_XY_CRUISE
        again (PX4 Navigator set_cruising_speed / reset_cruising_speed). The caller checks the
        range (cruise_speed.cruise_speed_problem)."""
        speed = float(speed_m_s)
        self._cruise_override_m_s = math.nan if is_default_request(speed) else speed

    # ------------------------------------------------------------------ task starts
    def start_idle(self) -> None:
        self._task = None

    def start_hold(self, pos_ned_m, vel_ned_m_s, yaw_rad: float) -> None:
        """Hold where the vehicle comes to rest from its current motion."""
        self._hold.start(pos_ned_m, vel_ned_m_s, yaw_rad, self._cfg.mpc_acc_hor)
        self._task = self._hold

    def hold_at(self, target_ned_m, yaw_rad: float) -> None:
        """Hold a given point (after a takeoff, PX4 holds the takeoff point)."""
        self._hold.start_at(target_ned_m, yaw_rad)
        self._task = self._hold

    def start_takeoff(self, alt_above_home_m: float) -> None:
        """Climb to alt_above_home_m; the climb starts from where the vehicle is at first armed update.
        The cruise speed goes back to MPC_XY_CRUISE (PX4 Takeoff::on_activation)."""
        self._cruise_override_m_s = math.nan
        self._takeoff.start(alt_above_home_m)
        self._task = self._takeoff

    def start_land(self, pos_ned_m, vel_ned_m_s, yaw_rad: float) -> None:
        self._land.start(pos_ned_m, vel_ned_m_s, yaw_rad, self._cfg.mpc_acc_hor)
        self._task = self._land

    def start_descend(self, yaw_rad: float) -> None:
        """Descend level where the vehicle is, without a horizontal position (descend.py)."""
        self._descend.start(yaw_rad)
        self._task = self._descend

    def start_rtl(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, home_ned_m) -> ReturnDestination:
        """Return to home, or to the closest rally point when it is nearer than home (PX4 RTL_TYPE 0)."""
        dest = return_destination(pos_ned_m, home_ned_m, self._rally)
        self._rtl.start(self._cfg, pos_ned_m, vel_ned_m_s, yaw_rad, dest.ned_m)
        self._task = self._rtl
        return dest

    def start_reposition(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, target_ned_m, speed_m_s: float) -> None:
        """Fly to target_ned_m, then hold it. North/east NaN: keep the point held (hold, reposition,
        takeoff; otherwise where the vehicle stops) and change only the altitude and yaw; down NaN:
        keep the altitude (that of the point held when holding). yaw_rad NaN: face the target when it
        is far (the held yaw when the point is kept). speed_m_s > 0 becomes the cruise speed; NaN or
        <= 0 keeps it in Hold and restores MPC_XY_CRUISE otherwise (PX4 navigator_main.cpp)."""
        held = self.phase in (HOLD, REPOSITION)
        held_d = self._track.target[2] if held else math.nan
        if not is_default_request(speed_m_s):
            self._cruise_override_m_s = float(speed_m_s)
        elif not held:
            self._cruise_override_m_s = math.nan
        target = [float(x) for x in target_ned_m]
        if not (math.isfinite(target[0]) and math.isfinite(target[1])):
            t = self._track.target
            if self.phase in _HELD_POINT_PHASES and math.isfinite(t[0]) and math.isfinite(t[1]):
                target[0], target[1] = t[0], t[1]
                if not math.isfinite(yaw_rad):
                    yaw_rad = self._track.yaw_rad
            else:
                target[0], target[1], _ = stopping_point(pos_ned_m, vel_ned_m_s, self._cfg.mpc_acc_hor)
        self._reposition.start(self._cfg, pos_ned_m, vel_ned_m_s, yaw_rad, target, held_d,
                               continuing=self.phase == REPOSITION)
        self._task = self._reposition

    def start_mission(self, items, progress, origin, pos_ned_m, vel_ned_m_s, yaw_rad: float, home_ned_m,
                      landed: bool, new_mission: bool) -> None:
        """Fly the mission from progress.current_seq (mission.py); a new upload starts at MPC_XY_CRUISE."""
        if new_mission:
            self._cruise_override_m_s = math.nan
        self._mission.start(items, progress, origin, self._cfg, pos_ned_m, vel_ned_m_s, yaw_rad, home_ned_m,
                            landed, new_mission)
        self._task = self._mission

    def jump_mission(self, seq: int, pos_ned_m, vel_ned_m_s, home_ned_m, landed: bool) -> None:
        """A new current item while the mission flies."""
        self._mission.jump_to(seq, self._cfg, pos_ned_m, vel_ned_m_s, home_ned_m, landed)

    def orbit(self, pos_ned_m, yaw_rad: float, centre_ned_m, shape: OrbitShape) -> None:
        """Orbit `shape` around centre_ned_m (NaN axes: keep the orbit's, a new orbit's is the
        vehicle's position); a new orbit starts unless one is flown."""
        new = self._task is not self._orbit
        self._orbit.apply(pos_ned_m, yaw_rad, centre_ned_m, shape, new, self._cfg.nav_mc_alt_rad)
        self._task = self._orbit

    def start_offboard(self, signal, yaw_rad: float) -> None:
        """Fly the latest setpoint of signal (commander/offboard_signal.OffboardSignal); yaw_rad is
        held while a setpoint leaves the yaw free."""
        self._offboard.start(signal, yaw_rad)
        self._task = self._offboard

    def start_manual(self, kind: str, source, yaw_rad: float) -> None:
        """Fly the sticks of source (commander/manual_mode.ManualMode) as manual.py's `kind`
        (POSITION, ALTITUDE, STABILIZED, ACRO); yaw_rad is the heading held until the yaw stick moves."""
        self._manual.start(kind, source, yaw_rad)
        self._task = self._manual

    @property
    def manual_kind(self) -> str | None:
        """What the manual task flies (manual.py's kinds), None when another task flies."""
        return self._manual.kind if self._task is self._manual else None

    # ------------------------------------------------------------------ update
    def update(self, t_us: int, armed: bool, pos_ned_m, vel_ned_m_s, yaw_rad: float,
               home_ned_m, landed: bool, ground_contact: bool, maybe_landed: bool) -> Setpoint:
        """The setpoint for this iteration. home_ned_m may hold NaN when no home is set."""
        dt_s = 0.0 if self._t_us < 0 else min(MAX_DT_S, max(0.0, (t_us - self._t_us) * 1e-6))
        self._t_us = t_us
        task, cfg = self._task, self._cfg
        if not armed or task is None:
            return self._out.idle()
        if task is self._offboard:     # the commander checks the estimate each kind of setpoint needs
            return self._offboard.fly(pos_ned_m, landed)
        if task is self._descend:      # needs no position: the vertical velocity only
            return self._descend.fly(cfg.mpc_land_speed, vel_ned_m_s[2], ground_contact, maybe_landed)
        if task is self._manual:       # likewise for each manual mode (commander/manual_mode.py)
            return self._manual.fly(t_us, dt_s, pos_ned_m, vel_ned_m_s, yaw_rad, landed)
        if not (math.isfinite(pos_ned_m[0]) and math.isfinite(pos_ned_m[2])):
            return self._no_position(landed)
        if task is self._hold:
            return self._hold.fly(pos_ned_m, vel_ned_m_s, yaw_rad, landed, cfg.mpc_acc_hor)
        if task is self._takeoff:
            return self._takeoff.fly(dt_s, cfg, pos_ned_m, yaw_rad, home_ned_m)
        if task is self._land:
            return self._land.fly(cfg, pos_ned_m, home_ned_m, ground_contact, maybe_landed)
        if task is self._mission:
            return self._mission.fly(t_us, dt_s, cfg, pos_ned_m, home_ned_m, landed, ground_contact, maybe_landed,
                                     self.cruise_speed_m_s)
        if task is self._reposition:
            sp = self._reposition.fly(dt_s, cfg, pos_ned_m, yaw_rad, self.cruise_speed_m_s)
            if self._reposition.arrived:
                self._task = self._hold
            return sp
        if task is self._orbit:
            return self._orbit.fly(dt_s, cfg, pos_ned_m, yaw_rad)
        return self._rtl.fly(t_us, dt_s, cfg, pos_ned_m, ground_contact, maybe_landed, self.cruise_speed_m_s)

    def _no_position(self, landed: bool) -> Setpoint:
        """No position estimate: idle on the ground, else stop moving (velocity zero)."""
        if landed:
            return self._out.idle()
        return self._out.fill(math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, self._track.yaw_rad)
