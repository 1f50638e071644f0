"""COMMAND_LONG / COMMAND_INT dispatch.

Every command gets exactly one COMMAND_ACK: ACCEPTED, DENIED with a STATUSTEXT giving the
reason (bad or out-of-range parameters, a mode PX4 does not have, a refusal by the
commander), TEMPORARILY_REJECTED for data not available yet, or UNSUPPORTED. Commands that
change the vehicle's state call the Commander contract (request_arm, request_mode, ...).
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from autopilot.events import WARNING
from autopilot.mavlink import messages as m
from autopilot.mavlink.command_location import altitude_amsl_m, global_location
from autopilot.mavlink.identity import CAPABILITIES, flight_sw_version, middleware_sw_version, vehicle_uid
from autopilot.commander.px4_modes import FLAG_CUSTOM_MODE_ENABLED, mode_name, normalize_requested_mode

ARM_FORCE_MAGIC = 21196        # MAV_CMD_COMPONENT_ARM_DISARM param2: force (MAVLink common.xml)
TAKEOFF_ALT_MIN_AMSL_M = -500.0   # below the Dead Sea shore (-430 m): no real place to take off from
TAKEOFF_ALT_MAX_AMSL_M = 10000.0  # above any airfield (highest ~4400 m) plus a multirotor's ceiling
REPOSITION_FLAGS_CHANGE_MODE = 1  # MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: PX4 repositions only with it (Commander.cpp)
# SPEED_TYPE (MAVLink common.xml): a multicopter has one horizontal cruise speed; PX4's navigator
# applies DO_CHANGE_SPEED's speed whatever its type ("not differentiating ground and airspeed yet").
SPEED_TYPES_HORIZONTAL = (mavlink.SPEED_TYPE_AIRSPEED, mavlink.SPEED_TYPE_GROUNDSPEED)

FAILURE_PARAM_MAX = 255       # FAILURE_UNIT, FAILURE_TYPE and the instance all fit a uint8 (common.xml)

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
FAILED = mavlink.MAV_RESULT_FAILED
TEMPORARILY_REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED

FRAMES_AMSL = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)


class CommandRequest(NamedTuple):
    command: int
    params: tuple          # param1..param7; for COMMAND_INT, params[4:6] are the ints x, y and params[6] is z
    frame: int             # MAV_FRAME of a COMMAND_INT, -1 for COMMAND_LONG
    source_system: int
    source_component: int

    @classmethod
    def from_command_long(cls, msg) -> "CommandRequest":
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        return cls(msg.command, p, -1, msg.get_srcSystem(), msg.get_srcComponent())

    @classmethod
    def from_command_int(cls, msg) -> "CommandRequest":
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        return cls(msg.command, p, msg.frame, msg.get_srcSystem(), msg.get_srcComponent())

    @property
    def is_int(self) -> bool:
        return self.frame >= 0


class CommandOutcome(NamedTuple):
    result: int
    replies: tuple = ()    # messages sent after the ACK (e.g. the one REQUEST_MESSAGE asked for)


def _whole(x: float, lo: int, hi: int) -> int | None:
    """x as an int if it is a finite whole number in [lo, hi], else None."""
    if not math.isfinite(x) or not float(x).is_integer():
        return None
    i = int(x)
    return i if lo <= i <= hi else None


class CommandDispatcher:
    """Handles one command for one link (the link supplies its stream scheduler)."""

    def __init__(self, app, vehicle_messages, encoder, system_id: int) -> None:
        self._app = app
        self._vm = vehicle_messages
        self._enc = encoder
        self._system_id = system_id
        self._handlers: dict[int, Callable] = {
            mavlink.MAV_CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
            mavlink.MAV_CMD_NAV_TAKEOFF: self._takeoff,
            mavlink.MAV_CMD_NAV_LAND: self._land,
            mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: self._rtl,
            mavlink.MAV_CMD_DO_REPOSITION: self._reposition,
            mavlink.MAV_CMD_DO_CHANGE_SPEED: self._change_speed,
            mavlink.MAV_CMD_DO_ORBIT: self._orbit,
            mavlink.MAV_CMD_DO_SET_MODE: self._set_mode_command,
            mavlink.MAV_CMD_DO_SET_HOME: self._set_home,
            mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: self._set_mission_current,
            mavlink.MAV_CMD_MISSION_START: self._mission_start,
            mavlink.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_message_interval,
            mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: self._get_message_interval,
            mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._request_capabilities,
            mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION: self._request_protocol_version,
            mavlink.MAV_CMD_INJECT_FAILURE: self._inject_failure,
        }

    def supports(self, command: int) -> bool:
        return command in self._handlers

    def handle(self, req: CommandRequest, link, now_us: int) -> CommandOutcome:
        handler = self._handlers.get(req.command)
        if handler is None:
            return CommandOutcome(UNSUPPORTED)
        return handler(req, link, now_us)

    # ----- refusals ----------------------------------------------------------------------
    def refuse(self, reason: str, result: int = DENIED) -> CommandOutcome:
        self._app.events.emit(WARNING, reason, "refusal")
        return CommandOutcome(result)

    def _commander_result(self, call: Callable, what: str) -> CommandOutcome:
        """Run a Commander request; on refusal make sure a STATUSTEXT says why."""
        events = self._app.events
        before = events.emitted_count
        result = call()
        if result.ok:
            return CommandOutcome(ACCEPTED)
        if events.emitted_count == before:   # the commander did not announce it itself
            events.emit(WARNING, f"{what} refused: {result.reason}" if result.reason else f"{what} refused",
                        "refusal")
        return CommandOutcome(TEMPORARILY_REJECTED if result.temporary else DENIED)

    # ----- vehicle commands --------------------------------------------------------------
    def _arm_disarm(self, req, link, now_us):
        arm = _whole(req.params[0], 0, 1)
        if arm is None:
            return self.refuse(f"arm/disarm: param1 must be 1 (arm) or 0 (disarm), got {req.params[0]}")
        force = req.params[1] == ARM_FORCE_MAGIC
        cmd = self._app.commander
        if arm:
            return self._commander_result(lambda: cmd.request_arm(force=force), "arming")
        return self._commander_result(lambda: cmd.request_disarm(force=force), "disarming")

    def _takeoff(self, req, link, now_us):
        """NAV_TAKEOFF: param7 altitude AMSL as PX4 reads it (relative frames: above home; NaN or
        below home + MIS_TAKEOFF_ALT: that minimum, the commander says so)."""
        alt_amsl_m = altitude_amsl_m(req, self._app.commander.status.home, "takeoff")
        if isinstance(alt_amsl_m, str):
            return self.refuse(alt_amsl_m)
        if alt_amsl_m == alt_amsl_m and not TAKEOFF_ALT_MIN_AMSL_M <= alt_amsl_m <= TAKEOFF_ALT_MAX_AMSL_M:
            return self.refuse(
                f"takeoff: altitude {alt_amsl_m:.1f} m AMSL outside "
                f"[{TAKEOFF_ALT_MIN_AMSL_M:.0f}, {TAKEOFF_ALT_MAX_AMSL_M:.0f}] m"
            )
        cmd = self._app.commander
        return self._commander_result(lambda: cmd.request_takeoff(alt_m=alt_amsl_m), "takeoff")

    def _inject_failure(self, req, link, now_us):
        """INJECT_FAILURE: param1 FAILURE_UNIT, param2 FAILURE_TYPE, param3 instance (0 all), gated
        by SYS_FAILURE_EN (DENIED while 0) and answered as PX4's handlers answer (faults/injection.py);
        an accepted failure is announced (WARNING), a refusal says why."""
        app = self._app
        unit, kind, instance = (_whole(p, 0, FAILURE_PARAM_MAX) for p in req.params[:3])
        if unit is None or kind is None or instance is None:
            return self.refuse(f"inject failure: unit {req.params[0]}, type {req.params[1]} and instance "
                               f"{req.params[2]} must be whole numbers 0..{FAILURE_PARAM_MAX}")
        outcome = app.faults.request(app.params.get("SYS_FAILURE_EN") == 1, unit, kind, instance)
        if outcome.result == ACCEPTED:
            app.events.emit(WARNING, outcome.text, "info")
            return CommandOutcome(ACCEPTED)
        return self.refuse(outcome.text, outcome.result)

    def _land(self, req, link, now_us):
        cmd = self._app.commander
        return self._commander_result(cmd.request_land, "land")

    def _rtl(self, req, link, now_us):
        cmd = self._app.commander
        return self._commander_result(cmd.request_rtl, "return to launch")

    def _reposition(self, req, link, now_us):
        """DO_REPOSITION: param1 ground speed m/s (-1 default), param2 MAV_DO_REPOSITION_FLAGS (bit 0
        CHANGE_MODE required: PX4 answers UNSUPPORTED without it), param4 yaw deg (NaN keep),
        param5/6 lat/lon (deg, or degE7 in COMMAND_INT x/y; NaN / INT32_MAX: keep the point held),
        param7 altitude (AMSL, or above home in a relative frame; NaN keep); all of lat, lon, alt
        and yaw NaN: pause (QGC's Pause). The vehicle flies there and holds (AUTO.LOITER), as PX4."""
        speed, flags, yaw_deg = req.params[0], req.params[1], req.params[3]
        if not (math.isfinite(flags) and 0 <= flags < 2**32 and int(flags) == REPOSITION_FLAGS_CHANGE_MODE):
            return self.refuse(f"reposition: param2 {flags} must be 1 (MAV_DO_REPOSITION_FLAGS_CHANGE_MODE)",
                               UNSUPPORTED)
        if math.isinf(speed) or math.isinf(yaw_deg):
            return self.refuse("reposition: speed and yaw must be finite or NaN")
        location = global_location(req, self._app.commander.status.home, "reposition")
        if isinstance(location, str):
            return self.refuse(location)
        lat, lon, alt = location
        yaw_rad = math.radians(yaw_deg) if yaw_deg == yaw_deg else math.nan
        cmd = self._app.commander
        return self._commander_result(
            lambda: cmd.request_reposition(lat, lon, alt, float(speed), yaw_rad), "reposition")

    def _change_speed(self, req, link, now_us):
        """DO_CHANGE_SPEED: param1 SPEED_TYPE (0 air, 1 ground: the one horizontal cruise speed of a
        multicopter; 2, 3 climb / descent: not supported), param2 speed m/s (-1, 0, NaN: back to
        MPC_XY_CRUISE; at most MPC_XY_VEL_MAX), param3 throttle (no throttle setpoint in a
        multicopter's auto modes: ignored). Reposition, Return and missions fly at it from now."""
        kind = _whole(req.params[0], 0, mavlink.SPEED_TYPE_DESCENT_SPEED)
        if kind is None:
            return self.refuse(f"change speed: param1 {req.params[0]} is not a SPEED_TYPE (0..3)")
        if kind not in SPEED_TYPES_HORIZONTAL:
            return self.refuse(f"change speed: speed type {kind} (climb/descent) not supported", UNSUPPORTED)
        cmd = self._app.commander
        return self._commander_result(lambda: cmd.request_change_speed(float(req.params[1])), "change speed")

    def _orbit(self, req, link, now_us):
        """DO_ORBIT: param1 radius m (+ clockwise, - counter-clockwise; NaN: the orbit's), param2
        tangential speed m/s (NaN: the orbit's, or 1 m/s), param3 ORBIT_YAW_BEHAVIOUR (NaN or 5:
        unchanged), param4 orbits (ignored: forever, as PX4), param5/6 centre lat/lon (NaN /
        INT32_MAX: the orbit's, or the vehicle's position), param7 centre altitude AMSL (relative
        frames: above home; NaN: the orbit's or the current one). POSCTL.ORBIT, as PX4."""
        location = global_location(req, self._app.commander.status.home, "orbit")
        if isinstance(location, str):
            return self.refuse(location)
        radius, speed, yaw_behaviour = (float(x) for x in req.params[0:3])
        lat, lon, alt = location
        cmd = self._app.commander
        return self._commander_result(
            lambda: cmd.request_orbit(radius, speed, yaw_behaviour, lat, lon, alt), "orbit")

    def _set_home(self, req, link, now_us):
        """DO_SET_HOME: param1 1 = here (the current estimate), else lat/lon/alt AMSL in param5-7."""
        if req.params[0] == 1:
            est = self._app.core.state
            lat, lon, alt = est.lat_deg, est.lon_deg, est.alt_m
        elif req.is_int:
            if req.frame not in FRAMES_AMSL:
                return self.refuse(f"set home: COMMAND_INT frame {req.frame} not supported (use GLOBAL_INT)")
            lat, lon, alt = req.params[4] * 1e-7, req.params[5] * 1e-7, req.params[6]   # degE7, degE7, m
        else:
            lat, lon, alt = req.params[4], req.params[5], req.params[6]
        if not all(math.isfinite(v) for v in (lat, lon, alt)) or abs(lat) > 90.0 or abs(lon) > 180.0:
            return self.refuse(f"set home: location {lat}, {lon}, {alt} m is not valid")
        cmd = self._app.commander
        return self._commander_result(lambda: cmd.set_home(lat, lon, alt), "set home")

    def _set_mission_current(self, req, link, now_us):
        """DO_SET_MISSION_CURRENT: param1 the item to fly next (-1: keep the current one); an item
        the mission does not have is FAILED (MAVLink common.xml). param2 (reset) is not used."""
        seq = _whole(req.params[0], -1, 0xFFFF)
        if seq is None:
            return self.refuse(f"set mission current: param1 {req.params[0]} is not an item number")
        progress = self._app.mission_progress
        if seq != -1 and not progress.request_current(seq):
            return self.refuse(f"set mission current: the mission has no item {seq} ({progress.total} items)", FAILED)
        return CommandOutcome(ACCEPTED)

    def _mission_start(self, req, link, now_us):
        """MISSION_START as PX4 takes it: param1 the item to start at (-1: the current one),
        param2 the last (not used: PX4 flies to the end); AUTO.MISSION, and arming when
        disarmed (PX4 Commander VEHICLE_CMD_MISSION_START: "switch to AUTO_MISSION and ARM")."""
        seq = _whole(req.params[0], -1, 0xFFFF)
        if seq is None:
            return self.refuse(f"mission start: param1 {req.params[0]} is not an item number (or -1)")
        cmd = self._app.commander
        outcome = self._commander_result(lambda: cmd.request_mission(None if seq < 0 else seq), "mission start")
        if outcome.result == ACCEPTED and not cmd.armed:
            return self._commander_result(cmd.request_arm, "arming")
        return outcome

    def _set_mode_command(self, req, link, now_us):
        sub = 0.0 if req.params[2] != req.params[2] else req.params[2]
        return self.set_mode(req.params[0], req.params[1], sub)

    def set_mode(self, base_mode: float, main_mode: float, sub_mode: float) -> CommandOutcome:
        """DO_SET_MODE (and the SET_MODE message): PX4 custom main/sub mode."""
        base = _whole(base_mode, 0, 255)
        main = _whole(main_mode, 0, 255)
        sub = _whole(sub_mode, 0, 255)
        if base is None or main is None or sub is None:
            return self.refuse(f"set mode: base/main/sub mode must be whole numbers 0..255, "
                               f"got {base_mode}/{main_mode}/{sub_mode}")
        if not base & FLAG_CUSTOM_MODE_ENABLED:
            return self.refuse("set mode: only PX4 custom modes are supported "
                               "(set MAV_MODE_FLAG_CUSTOM_MODE_ENABLED in base_mode)")
        mode = normalize_requested_mode(main, sub)
        if mode is None:
            return self.refuse(f"set mode: PX4 has no mode {mode_name(main, sub)}")
        cmd = self._app.commander
        return self._commander_result(lambda: cmd.request_mode(mode.main_mode, mode.sub_mode),
                                      f"mode {mode_name(*mode)}")

    # ----- message requests and rates ----------------------------------------------------
    def _message_id(self, x: float) -> int | None:
        return _whole(x, 0, 0xFFFFFF)

    def _request_message(self, req, link, now_us):
        msg_id = self._message_id(req.params[0])
        if msg_id is None:
            return self.refuse(f"request message: param1 {req.params[0]} is not a message id")
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return CommandOutcome(ACCEPTED, (self.autopilot_version(),))
        if msg_id == m.ProtocolVersionMessage.MSG_ID:
            return CommandOutcome(ACCEPTED, (m.protocol_version(self._enc),))
        if not self._vm.can_build(msg_id):
            return CommandOutcome(UNSUPPORTED)
        msg = self._vm.build(msg_id, now_us)
        if msg is None:   # e.g. HOME_POSITION before home is set: ask again later
            return CommandOutcome(TEMPORARILY_REJECTED)
        return CommandOutcome(ACCEPTED, (msg,))

    def _set_message_interval(self, req, link, now_us):
        msg_id = self._message_id(req.params[0])
        if msg_id is None:
            return self.refuse(f"set message interval: param1 {req.params[0]} is not a message id")
        if not link.scheduler.has_stream(msg_id):
            return CommandOutcome(UNSUPPORTED)
        interval = req.params[1]
        if not math.isfinite(interval) or interval < -1:
            return self.refuse(f"set message interval: interval {interval} us must be -1 (off), 0 (default) "
                               "or positive")
        interval_us = -1 if interval < 0 else int(round(interval))
        link.scheduler.set_interval(msg_id, interval_us, link.schedule_us)
        return CommandOutcome(ACCEPTED)

    def _get_message_interval(self, req, link, now_us):
        msg_id = self._message_id(req.params[0])
        if msg_id is None:
            return self.refuse(f"get message interval: param1 {req.params[0]} is not a message id")
        if not link.scheduler.has_stream(msg_id):
            return CommandOutcome(ACCEPTED, (m.message_interval(self._enc, msg_id, 0),))   # 0: not available
        interval_us = link.scheduler.interval_us(msg_id)
        return CommandOutcome(ACCEPTED, (m.message_interval(self._enc, msg_id, interval_us or -1),))

    def _request_capabilities(self, req, link, now_us):
        return CommandOutcome(ACCEPTED, (self.autopilot_version(),))

    def _request_protocol_version(self, req, link, now_us):
        return CommandOutcome(ACCEPTED, (m.protocol_version(self._enc),))

    def autopilot_version(self):
        return m.autopilot_version(self._enc, CAPABILITIES, flight_sw_version(), middleware_sw_version(),
                                   vehicle_uid(self._system_id))
