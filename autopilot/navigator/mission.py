"""Mission (AUTO.MISSION): walk the uploaded mission items, one at a time, as PX4's navigator does.

Position items (takeoff, waypoint, loiters, land) fly a smooth path (path_smoothing.py) to their
point; a waypoint with no hold time is passed through, its corner cut inside its acceptance
radius (param2, else NAV_ACC_RAD), toward the next position item. An item is reached within its
acceptance radius horizontally and NAV_MC_ALT_RAD vertically (PX4 MissionBlock::is_mission_item_reached);
then it holds for its hold time (waypoint param1, LOITER_TIME param1), forever (LOITER_UNLIM) or
lands (LAND). Other items act at once: DO_CHANGE_SPEED, DO_JUMP (with its repeat count),
DO_SET_HOME and RETURN_TO_LAUNCH (asked of the commander through `requests`), NAV_DELAY (hold
where the vehicle stops for param1 s). On the ground the mission starts with a climb: its
takeoff item's, or PX4's implicit one to MIS_TAKEOFF_ALT. Progress (current item, reached items,
mission state) is kept in the shared MissionProgress, which the MAVLink side reports.

Heading: an item's yaw (param4), else the nose toward the waypoint (PX4 MPC_YAW_MODE 0); the
setpoint turns to it at MPC_YAWRAUTO_MAX with its rate as feed-forward (yaw_slew.py, PX4
FlightTaskAuto::_limitYawRate), not in one step at the corner.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.params import CommanderConfig
from autopilot.mission.items import DEG_E7_PER_DEG
from autopilot.navigator import mission_targets as mt
from autopilot.navigator.carrot import YAW_TOWARD_HOME_MIN_DIST_M
from autopilot.navigator.land import LandTask
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.takeoff import TakeoffTask
from autopilot.navigator.track import Track
from autopilot.navigator.yaw_slew import YawSlew
from autopilot.setpoint import Setpoint

MISSION = "mission"
MISSION_TAKEOFF = "mission_takeoff"
MISSION_LAND = "mission_land"

STATE_ACTIVE = mavlink.MISSION_STATE_ACTIVE
STATE_COMPLETE = mavlink.MISSION_STATE_COMPLETE

# Stages of the current item
_CLIMB, _GOTO, _WAIT, _LAND, _DONE = "climb", "goto", "wait", "land", "done"
_WAIT_FOREVER_US = -1


class MissionTask:
    """The navigator's mission task; the commander starts it and reads `requests` after each update."""

    def __init__(self, track: Track, out: SetpointWriter, takeoff: TakeoffTask, land: LandTask, smoother) -> None:
        self._track = track
        self._out = out
        self._takeoff = takeoff
        self._land = land
        self._smoother = smoother
        self._yaw = YawSlew()               # the flown yaw setpoint, toward self._track.yaw_rad
        # for the commander, after each update: ("rtl",), ("set_home", lat, lon, alt_amsl),
        # ("set_home_here",), ("hold", reason), ("speed", m/s: DO_CHANGE_SPEED, NaN: MPC_XY_CRUISE)
        self.requests: list[tuple] = []
        self._cruise_m_s = math.nan         # the navigator's cruise speed, each update
        self._items: tuple = ()
        self._progress = None
        self._origin = None
        self._jump_counts: dict[int, int] = {}
        self._seq = 0
        self._stage = _DONE
        self._target = [math.nan] * 3
        self._leg_start = [math.nan] * 3
        self._next_target = None
        self._wait_until_us = _WAIT_FOREVER_US
        self._t_us = 0

    @property
    def phase(self) -> str:
        if self._stage == _CLIMB:
            return MISSION_TAKEOFF
        if self._stage == _LAND:
            return MISSION_LAND
        return MISSION

    @property
    def finished(self) -> bool:
        return self._stage == _DONE

    # ------------------------------------------------------------------ start / jump
    def start(self, items, progress, origin, cfg: CommanderConfig, pos_ned_m, vel_ned_m_s, yaw_rad: float,
              home_ned_m, landed: bool, new_mission: bool) -> None:
        """Start (or resume) the mission at progress.current_seq from where the vehicle is."""
        self._items = tuple(items)
        self._progress = progress
        self._origin = origin
        self.requests = []
        if new_mission:
            self._jump_counts = {}
        self._track.yaw_rad = yaw_rad
        self._yaw.reset(yaw_rad)
        self._smoother.reset(pos_ned_m, vel_ned_m_s)
        progress.set_state(STATE_ACTIVE)
        if landed and not self._starts_with_takeoff(progress.current_seq):
            self._begin_climb(cfg.mis_takeoff_alt)     # PX4: implicit takeoff first
            self._seq = progress.current_seq
            return
        self._enter(progress.current_seq, cfg, pos_ned_m, home_ned_m, landed)

    def jump_to(self, seq: int, cfg: CommanderConfig, pos_ned_m, vel_ned_m_s, home_ned_m, landed: bool) -> None:
        """MISSION_SET_CURRENT while flying the mission: fly item seq next, from here."""
        self._smoother.reset(pos_ned_m, vel_ned_m_s)
        self._enter(seq, cfg, pos_ned_m, home_ned_m, landed)

    # ------------------------------------------------------------------ update
    def fly(self, t_us: int, dt_s: float, cfg: CommanderConfig, pos_ned_m, home_ned_m, landed: bool,
            ground_contact: bool, maybe_landed: bool, cruise_speed_m_s: float) -> Setpoint:
        """cruise_speed_m_s: the navigator's horizontal speed now (MPC_XY_CRUISE unless
        DO_CHANGE_SPEED, from the mission or a ground station, set another)."""
        self._t_us = t_us
        self._cruise_m_s = float(cruise_speed_m_s)
        self._smoother.apply_config(cfg)
        stage = self._stage
        if stage == _CLIMB:
            sp = self._takeoff.fly(dt_s, cfg, pos_ned_m, self._track.yaw_rad, home_ned_m)
            if self._takeoff.done:
                self._after_climb(cfg, pos_ned_m, home_ned_m, landed)
            return sp
        if stage == _GOTO:
            return self._fly_leg(dt_s, cfg, pos_ned_m, home_ned_m, landed)
        if stage == _WAIT:
            if self._wait_until_us != _WAIT_FOREVER_US and t_us >= self._wait_until_us:
                self._enter(self._seq + 1, cfg, pos_ned_m, home_ned_m, landed)
                return self.fly(t_us, 0.0, cfg, pos_ned_m, home_ned_m, landed, ground_contact, maybe_landed,
                                cruise_speed_m_s)
            return self._hold_target(dt_s)
        if stage == _LAND:
            if landed:
                self._finish()
                return self._out.idle()
            return self._land.fly(cfg, pos_ned_m, home_ned_m, ground_contact, maybe_landed)
        if landed:
            return self._out.idle()
        return self._hold_target(dt_s)

    # ------------------------------------------------------------------ items
    def _enter(self, seq: int, cfg: CommanderConfig, pos_ned_m, home_ned_m, landed: bool) -> None:
        """Make item seq current, running DO items at once, until a position item or the end."""
        for _ in range(len(self._items) + 1):       # a DO_JUMP loop without a position item ends here
            if seq >= len(self._items):
                self._finish()
                return
            self._seq = seq
            self._progress.advance_to(seq)
            item = self._items[seq]
            nxt = self._run_do_item(item, seq, cfg)
            if nxt is None:
                self._start_position_item(item, cfg, pos_ned_m, home_ned_m, landed)
                return
            if nxt < 0:             # the commander takes over (RTL)
                return
            seq = nxt
        self.requests.append(("hold", f"Mission stopped: item {seq + 1}: DO_JUMP loop without a position item"))
        self._finish()

    def _run_do_item(self, item, seq: int, cfg: CommanderConfig) -> int | None:
        """Run an item that acts at once; returns the next item's index, -1 when the commander
        takes over, None for an item that flies (or waits)."""
        cmd = item.command
        if cmd == mt.DO_CHANGE_SPEED:     # PX4: param2 > 0 sets the cruising speed, else resets it
            speed = float(item.param2)
            speed = speed if math.isfinite(speed) and speed > 0.0 else math.nan
            self.requests.append(("speed", speed))
            self._cruise_m_s = speed
            return seq + 1
        if cmd == mt.DO_JUMP:
            return self._jump_target(item, seq)
        if cmd == mt.DO_SET_HOME:
            if item.param1 == 1:
                self.requests.append(("set_home_here",))
            else:
                self.requests.append(("set_home", item.x / DEG_E7_PER_DEG, item.y / DEG_E7_PER_DEG, float(item.z)))
            return seq + 1
        if cmd == mt.NAV_RETURN_TO_LAUNCH:      # the mission ends in Return mode (PX4 switches to RTL)
            self._progress.note_reached(seq)
            self._finish()
            self.requests.append(("rtl",))
            return -1
        if cmd in mt.POSITION_COMMANDS or cmd == mt.NAV_DELAY:
            return None
        return seq + 1                              # refused at upload; skipped if one slips through

    def _jump_target(self, item, seq: int) -> int:
        """PX4 DO_JUMP: jump to param1 until it was taken param2 times (negative: always)."""
        target, repeat = int(item.param1), int(item.param2) if math.isfinite(item.param2) else 0
        done = self._jump_counts.get(seq, 0)
        if repeat >= 0 and done >= repeat:
            return seq + 1
        self._jump_counts[seq] = done + 1
        return target if 0 <= target < len(self._items) else seq + 1

    def _start_position_item(self, item, cfg: CommanderConfig, pos_ned_m, home_ned_m, landed: bool) -> None:
        if item.command == mt.NAV_DELAY:
            self._target = [float(v) for v in pos_ned_m]      # wait where the vehicle is
            self._wait(float(item.param1))
            return
        target = mt.target_ned_m(item, self._origin, self._home_alt_m(home_ned_m), pos_ned_m)
        if item.command == mt.NAV_TAKEOFF and landed:
            height_m = home_ned_m[2] - target[2]
            self._begin_climb(max(height_m, cfg.mis_takeoff_alt))
            return
        self._leg_start = [float(p) for p in pos_ned_m] if self._stage != _GOTO else list(self._target)
        self._target = list(target)
        if item.command == mt.NAV_LAND:
            self._target[2] = float(pos_ned_m[2])   # fly there at the current altitude, then land
        self._next_target = self._pass_through_next(item, self._seq, pos_ned_m, home_ned_m)
        self._aim_yaw(item)
        self._stage = _GOTO

    def _pass_through_next(self, item, seq: int, pos_ned_m, home_ned_m):
        """The next position item's point when this waypoint is flown through (no hold time)."""
        if item.command not in mt.PASS_THROUGH_COMMANDS or mt.hold_time_s(item) > 0.0:
            return None
        for later in self._items[seq + 1:]:
            if later.command in (mt.DO_CHANGE_SPEED, mt.DO_SET_HOME):
                continue
            if later.command in mt.POSITION_COMMANDS and later.command != mt.NAV_LAND:
                return mt.target_ned_m(later, self._origin, self._home_alt_m(home_ned_m), pos_ned_m)
            return None
        return None

    def _aim_yaw(self, item) -> None:
        yaw = mt.yaw_rad(item)
        if math.isfinite(yaw):
            self._track.yaw_rad = yaw
            return
        dn, de = self._target[0] - self._leg_start[0], self._target[1] - self._leg_start[1]
        if math.hypot(dn, de) > YAW_TOWARD_HOME_MIN_DIST_M:
            self._track.yaw_rad = math.atan2(de, dn)   # PX4 MPC_YAW_MODE 0: front toward the waypoint

    # ------------------------------------------------------------------ stages
    def _begin_climb(self, height_m: float) -> None:
        """Climb straight up to height_m above home (the takeoff task), then go on with the item."""
        self._takeoff.start(height_m)
        self._stage = _CLIMB

    def _after_climb(self, cfg: CommanderConfig, pos_ned_m, home_ned_m, landed: bool) -> None:
        self._smoother.reset(pos_ned_m, (0.0, 0.0, 0.0))
        self._yaw.reset(self._track.yaw_rad)         # the heading the climb held
        item = self._items[self._seq] if self._seq < len(self._items) else None
        self._stage = _WAIT                          # not a leg: the next item starts from here
        if item is not None and item.command == mt.NAV_TAKEOFF:
            self._progress.note_reached(self._seq)
            self._enter(self._seq + 1, cfg, pos_ned_m, home_ned_m, False)
        else:
            self._enter(self._seq, cfg, pos_ned_m, home_ned_m, False)

    def _fly_leg(self, dt_s: float, cfg: CommanderConfig, pos_ned_m, home_ned_m, landed: bool) -> Setpoint:
        item = self._items[self._seq]
        radius_m = mt.acceptance_radius_m(item, cfg.nav_acc_rad)
        speed = self._cruise_m_s if math.isfinite(self._cruise_m_s) else cfg.mpc_xy_cruise
        path = self._smoother.update(dt_s, pos_ned_m, self._leg_start, self._target, self._next_target,
                                     speed, radius_m)
        yaw = self._yaw.update(self._track.yaw_rad, dt_s)
        sp = self._out.fill_path(path, yaw, self._smoother.limits, self._yaw.yawspeed_rad_s)
        if self._reached(pos_ned_m, radius_m, cfg):
            self._on_reached(item, cfg, pos_ned_m, home_ned_m, landed)
        return sp

    def _reached(self, pos_ned_m, radius_m: float, cfg: CommanderConfig) -> bool:
        t = self._target
        horizontal = math.hypot(t[0] - pos_ned_m[0], t[1] - pos_ned_m[1])
        return horizontal <= radius_m and abs(t[2] - pos_ned_m[2]) <= cfg.nav_mc_alt_rad

    def _on_reached(self, item, cfg: CommanderConfig, pos_ned_m, home_ned_m, landed: bool) -> None:
        cmd = item.command
        if cmd == mt.NAV_LAND:
            self._land.start_at(self._target[0], self._target[1])
            self._stage = _LAND
            return
        self._progress.note_reached(self._seq)
        if cmd == mt.NAV_LOITER_UNLIM:
            self._stage = _WAIT
            self._wait_until_us = _WAIT_FOREVER_US
            return
        hold_s = mt.hold_time_s(item)
        if hold_s > 0.0:
            self._wait(hold_s)
            return
        self._enter(self._seq + 1, cfg, pos_ned_m, home_ned_m, landed)

    def _wait(self, seconds: float) -> None:
        self._stage = _WAIT
        seconds = seconds if math.isfinite(seconds) and seconds > 0.0 else 0.0
        self._wait_until_us = self._t_us + int(round(seconds * 1e6))

    def _hold_target(self, dt_s: float) -> Setpoint:
        t = self._target
        yaw = self._yaw.update(self._track.yaw_rad, dt_s)
        return self._out.fill(t[0], t[1], t[2], 0.0, 0.0, 0.0, yaw, yawspeed_rad_s=self._yaw.yawspeed_rad_s)

    def _finish(self) -> None:
        if self._stage == _LAND:
            self._progress.note_reached(self._seq)
        self._stage = _DONE
        self._progress.set_state(STATE_COMPLETE)

    # ------------------------------------------------------------------ helpers
    def _starts_with_takeoff(self, seq: int) -> bool:
        for item in self._items[seq:]:
            if item.command == mt.NAV_TAKEOFF:
                return True
            if item.command in mt.POSITION_COMMANDS:
                return False
        return False

    def _home_alt_m(self, home_ned_m) -> float:
        if self._origin is None or not math.isfinite(home_ned_m[2]):
            return math.nan
        return self._origin.alt_m - float(home_ned_m[2])
