"""Navigator: the setpoint each flight task flies, one update per iteration (pure logic, sim time).

Tasks, started by the commander on mode entry (one module each):
- idle        armed or not, on the ground: motors at idle (Setpoint.idle).
- hold        hold.py: the stopping point reached when the task started (AUTO.LOITER, RC-less POSCTL).
- takeoff     takeoff.py: climb to the takeoff altitude above home; `takeoff_done` near it.
- land        land.py: descend (PX4 MPC_LAND_ALT1/ALT2 profile), idle at ground contact.
- rtl         rtl.py: climb, fly home, descend, wait, land at home.
- reposition  reposition.py: fly to a point, then hold it.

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
from autopilot.navigator.hold import HOLD, HoldTask
from autopilot.navigator.land import LAND, LandTask
from autopilot.navigator.reposition import REPOSITION, RepositionTask
from autopilot.navigator.rtl import RTL_LAND, RTL_PHASES, RtlTask
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.takeoff import TakeoffTask
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

IDLE = "idle"
MAX_DT_S = 0.1                 # a carrot never moves by more than this much time per update, s

_LANDING_PHASES = (LAND, RTL_LAND)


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
        self._task = None              # None: idle
        self._t_us = -1

    # ------------------------------------------------------------------ configuration and state
    def apply_config(self, config: CommanderConfig) -> None:
        self._cfg = config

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
    def target_ned_m(self) -> tuple[float, float, float]:
        """The task's fixed target (hold point, takeoff point, Return altitude point), NED m."""
        t = self._track.target
        return (t[0], t[1], t[2])

    @property
    def vz_setpoint_down_m_s(self) -> float:
        """Commanded vertical speed (down positive) of the last update; NaN when idle."""
        return self._out.vz_sp_down_m_s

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
        """Climb to alt_above_home_m; the climb starts from where the vehicle is at first armed update."""
        self._takeoff.start(alt_above_home_m)
        self._task = self._takeoff

    def start_land(self, pos_ned_m, vel_ned_m_s, yaw_rad: float) -> None:
        self._land.start(pos_ned_m, vel_ned_m_s, yaw_rad, self._cfg.mpc_acc_hor)
        self._task = self._land

    def start_rtl(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, home_ned_m) -> None:
        self._rtl.start(self._cfg, pos_ned_m, vel_ned_m_s, yaw_rad, home_ned_m)
        self._task = self._rtl

    def start_reposition(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, target_ned_m, speed_m_s: float) -> None:
        """Fly to target_ned_m (down NaN: keep the altitude, that of the point held when holding)
        at speed_m_s horizontally, then hold it. yaw_rad NaN: face the target when it is far."""
        held_d = self._track.target[2] if self.phase in (HOLD, REPOSITION) else math.nan
        self._reposition.start(self._cfg, pos_ned_m, vel_ned_m_s, yaw_rad, target_ned_m, speed_m_s, held_d,
                               continuing=self.phase == REPOSITION)
        self._task = self._reposition

    # ------------------------------------------------------------------ update
    def update(self, t_us: int, armed: bool, pos_ned_m, vel_ned_m_s, yaw_rad: float,
               home_ned_m, landed: bool, ground_contact: bool, maybe_landed: bool) -> Setpoint:
        """The setpoint for this iteration. home_ned_m may hold NaN when no home is set."""
        dt_s = 0.0 if self._t_us < 0 else min(MAX_DT_S, max(0.0, (t_us - self._t_us) * 1e-6))
        self._t_us = t_us
        task, cfg = self._task, self._cfg
        if not armed or task is None:
            return self._out.idle()
        if not (math.isfinite(pos_ned_m[0]) and math.isfinite(pos_ned_m[2])):
            return self._no_position(landed)
        if task is self._hold:
            return self._hold.fly(pos_ned_m, vel_ned_m_s, yaw_rad, landed, cfg.mpc_acc_hor)
        if task is self._takeoff:
            return self._takeoff.fly(dt_s, cfg, pos_ned_m, yaw_rad, home_ned_m)
        if task is self._land:
            return self._land.fly(cfg, pos_ned_m, home_ned_m, ground_contact, maybe_landed)
        if task is self._reposition:
            sp = self._reposition.fly(dt_s, cfg, pos_ned_m, yaw_rad)
            if self._reposition.arrived:
                self._task = self._hold
            return sp
        return self._rtl.fly(t_us, dt_s, cfg, pos_ned_m, home_ned_m, ground_contact, maybe_landed)

    def _no_position(self, landed: bool) -> Setpoint:
        """No position estimate: idle on the ground, else stop moving (velocity zero)."""
        if landed:
            return self._out.idle()
        return self._out.fill(math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, self._track.yaw_rad)
