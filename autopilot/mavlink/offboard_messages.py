"""SET_POSITION_TARGET_LOCAL_NED, SET_POSITION_TARGET_GLOBAL_INT and SET_ATTITUDE_TARGET read as PX4's
MAVLink receiver reads them, into an OffboardSetpoint (commander/offboard_signal.py) or a Rejected.

Facts from PX4 v1.14.3 src/modules/mavlink/mavlink_receiver.cpp (handle_message_set_position_target_
local_ned, _global_int, handle_message_set_attitude_target, fill_thrust):
- A type_mask bit set ignores that field (NaN); a field not ignored but NaN stays NaN, which
  downstream means "not set". The message counts when it sets a position, velocity or
  acceleration (any component not NaN); otherwise "SET_POSITION_TARGET_LOCAL_NED invalid"
  (a critical STATUSTEXT). The FORCE bit with an acceleration: "... force not supported".
- LOCAL_NED frames: MAV_FRAME_LOCAL_NED as given; MAV_FRAME_BODY_NED: the velocity rotated by the
  current yaw (north/east; down as given), the acceleration by the current attitude, no position
  (a position-only BODY_NED setpoint is "invalid"; PX4 maintainers, PX4-Autopilot pull request
  27806: BODY_NED position setpoints have never been supported); any component's ignore bit
  ignores that whole vector. Every other frame, LOCAL_OFFSET_NED and BODY_OFFSET_NED included:
  "SET_POSITION_TARGET_LOCAL_NED coordinate frame N unsupported".
- GLOBAL_INT: the position only when none of x, y, z is ignored, then lat/lon degE7 projected into
  the local frame and alt per frame: GLOBAL_INT AMSL, GLOBAL_RELATIVE_ALT_INT above home (no home:
  ignored, no message), GLOBAL_TERRAIN_ALT_INT above the terrain estimate (this stack has none:
  ignored, as PX4 without a valid terrain altitude); other frames "SET_POSITION_TARGET_GLOBAL_INT
  invalid coordinate frame N". No global position estimate: ignored. Velocity and acceleration
  are NED.
- SET_ATTITUDE_TARGET: an attitude unless ATTITUDE_IGNORE, body rates when neither the roll nor
  the pitch rate is ignored (the yaw rate may be: NaN); thrust: THRUST_BODY_SET takes thrust_body
  (a multirotor flies its -z component), else `thrust` unless THROTTLE_IGNORE, else zero thrust
  (PX4's zero-initialised setpoint). With an attitude, body_yaw_rate (unless ignored) is its
  yaw-rate feed-forward; an attitude wins over rates (control mode precedence). Neither: ignored.
Beyond PX4 (which passes such values on), for a sane state here: an infinity in a field the
type_mask does not ignore (checked first, before a rotation or projection could hide it),
latitudes and longitudes out of range, and a quaternion whose norm is not within
setpoint.UNIT_QUATERNION_TOLERANCE of 1 are rejected; the quaternion is normalised; thrust is
limited to [0, 1] (PX4's allocator saturates it); a NaN body yaw rate is 0 (PX4 hands the NaN to
its rate controller).
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.offboard_signal import NAN3, OffboardSetpoint
from autopilot.estimator.attitude_filter import quat_to_dcm
from autopilot.events import CRITICAL, WARNING
from autopilot.mavlink.setpoint_messages import (
    IGNORE_ACCEL, IGNORE_AXIS_ACC, IGNORE_AXIS_POS, IGNORE_AXIS_VEL, IGNORE_POS, IGNORE_VEL,
)
from autopilot.mission.items import DEG_E7_PER_DEG
from autopilot.setpoint import inner_loop_problem
from contract.mavlink_framing import V2_MARKER, full_payload

ATTITUDE_TARGET_TYPEMASK_THRUST_BODY_SET = 32   # MAVLink common.xml (pymavlink 2.4.50 lacks it)
# SET_ATTITUDE_TARGET's MAVLink 2 payload (common.xml, fields by size, extensions last): time_boot_ms,
# q[4], body roll/pitch/yaw rate, thrust, target system and component, type_mask, then the
# thrust_body[3] extension
SET_ATTITUDE_TARGET_WIRE = struct.Struct("<I4f3ffBBB3f")
SET_ATTITUDE_TARGET_BASE_LEN = SET_ATTITUDE_TARGET_WIRE.size - struct.calcsize("<3f")   # before thrust_body

LOCAL_NED = "SET_POSITION_TARGET_LOCAL_NED"
GLOBAL_INT = "SET_POSITION_TARGET_GLOBAL_INT"
ATTITUDE = "SET_ATTITUDE_TARGET"

PX4_ANNOUNCES = CRITICAL     # a refusal PX4 announces (mavlink_log_critical)
OWN_CHECK = WARNING          # a check PX4 does not make (it would pass the value on)


@dataclass(frozen=True)
class Rejected:
    """A setpoint message not taken: `category` counts it and rate-limits its reports, `text` says
    why, `statustext` the STATUSTEXT severity: PX4_ANNOUNCES, OWN_CHECK (the default) or None (PX4
    drops it silently)."""
    category: str
    text: str
    statustext: int | None = OWN_CHECK


def _masked(value: float, ignored: bool) -> float:
    return math.nan if ignored else float(value)


def _masked3(values, type_mask: int, bits) -> tuple[float, float, float]:
    return tuple(_masked(v, type_mask & bit) for v, bit in zip(values, bits))   # type: ignore[return-value]


def _infinite(message: str, **vectors) -> Rejected | None:
    """The first vector (or value) holding an infinity, named: PX4 would fly it, this stack refuses it."""
    for name, values in vectors.items():
        values = values if isinstance(values, tuple) else (values,)
        if any(math.isinf(v) for v in values):
            return Rejected("non_finite", f"{message}: {name} {values} is not finite")
    return None


def _moving_setpoint(message: str, pos, vel, acc, yaw: float, yawspeed: float, msg):
    """The setpoint, or PX4's refusals: force and nothing-to-fly (the values checked for
    infinities by the caller, before any rotation or projection)."""
    if any(math.isfinite(a) for a in acc) and msg.type_mask & mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET:
        return Rejected("force", f"{message} force not supported", statustext=PX4_ANNOUNCES)
    setpoint = OffboardSetpoint(pos_ned_m=pos, vel_ned_m_s=vel, acc_ned_m_s2=acc, yaw_rad=yaw, yawspeed_rad_s=yawspeed)
    if setpoint.kind is None:
        return Rejected("invalid", f"{message} invalid", statustext=PX4_ANNOUNCES)
    return setpoint


def _yaw_and_rate(msg) -> tuple[float, float]:
    m = msg.type_mask
    return (_masked(msg.yaw, m & mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE),
            _masked(msg.yaw_rate, m & mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE))


def from_local_ned(msg, yaw_rad: float, q_ned_frd) -> OffboardSetpoint | Rejected:
    """SET_POSITION_TARGET_LOCAL_NED with the vehicle's yaw (rad) and attitude q [w, x, y, z]
    (FRD -> NED) for the BODY_NED frame."""
    m = msg.type_mask
    pos = _masked3((msg.x, msg.y, msg.z), m, IGNORE_AXIS_POS)
    vel = _masked3((msg.vx, msg.vy, msg.vz), m, IGNORE_AXIS_VEL)
    acc = _masked3((msg.afx, msg.afy, msg.afz), m, IGNORE_AXIS_ACC)
    yaw, yawspeed = _yaw_and_rate(msg)
    bad = _infinite(LOCAL_NED, position=pos, velocity=vel, acceleration=acc, yaw=yaw, yaw_rate=yawspeed)
    if bad is not None:                     # before a rotation mixes them
        return bad
    if msg.coordinate_frame == mavlink.MAV_FRAME_BODY_NED:
        pos = NAN3
        vel = NAN3 if m & IGNORE_VEL else _rotate_by_yaw(vel, yaw_rad)
        acc = NAN3 if m & IGNORE_ACCEL else _rotate_by_attitude(acc, q_ned_frd)
    elif msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
        return Rejected("frame", f"{LOCAL_NED} coordinate frame {msg.coordinate_frame} unsupported",
                        statustext=PX4_ANNOUNCES)
    return _moving_setpoint(LOCAL_NED, pos, vel, acc, yaw, yawspeed, msg)


def _rotate_by_yaw(v_frd, yaw_rad: float) -> tuple[float, float, float]:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return (c * v_frd[0] - s * v_frd[1], s * v_frd[0] + c * v_frd[1], float(v_frd[2]))


def _rotate_by_attitude(v_frd, q) -> tuple[float, float, float]:
    r_ned_frd = np.empty((3, 3))
    quat_to_dcm(np.asarray(q, dtype=float), r_ned_frd)
    n, e, d = r_ned_frd @ np.asarray(v_frd, dtype=float)
    return (float(n), float(e), float(d))


def from_global_int(msg, origin, home_alt_m: float) -> OffboardSetpoint | Rejected:
    """SET_POSITION_TARGET_GLOBAL_INT with the estimator's LocalOrigin (None: no global position)
    and home's altitude AMSL (NaN: no home)."""
    m = msg.type_mask
    alt = _masked(msg.alt, m & IGNORE_POS)          # lat/lon are integers: always finite
    vel = _masked3((msg.vx, msg.vy, msg.vz), m, IGNORE_AXIS_VEL)
    acc = _masked3((msg.afx, msg.afy, msg.afz), m, IGNORE_AXIS_ACC)
    yaw, yawspeed = _yaw_and_rate(msg)
    bad = _infinite(GLOBAL_INT, alt=alt, velocity=vel, acceleration=acc, yaw=yaw, yaw_rate=yawspeed)
    if bad is not None:
        return bad
    pos = NAN3
    if not m & IGNORE_POS:
        located = _global_position(msg, origin, home_alt_m)
        if isinstance(located, Rejected):
            return located
        pos = located
    result = _moving_setpoint(GLOBAL_INT, pos, vel, acc, yaw, yawspeed, msg)
    if isinstance(result, Rejected) and result.category == "invalid":
        return Rejected("nothing_set", f"{GLOBAL_INT} sets nothing", statustext=None)   # PX4: no word
    return result


def _global_position(msg, origin, home_alt_m: float):
    frame = msg.coordinate_frame
    if frame not in (mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                     mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT):
        return Rejected("frame", f"{GLOBAL_INT} invalid coordinate frame {frame}", statustext=PX4_ANNOUNCES)
    if origin is None:
        return Rejected("no_global_position", f"{GLOBAL_INT}: no global position estimate yet", statustext=None)
    if frame == mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT:
        return Rejected("no_terrain", f"{GLOBAL_INT}: no terrain altitude estimate (no distance sensor)",
                        statustext=None)
    lat_deg, lon_deg = msg.lat_int / DEG_E7_PER_DEG, msg.lon_int / DEG_E7_PER_DEG
    if not (abs(lat_deg) <= 90.0 and abs(lon_deg) <= 180.0):
        return Rejected("location", f"{GLOBAL_INT}: lat/lon {lat_deg:.7f}, {lon_deg:.7f} out of range")
    if frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT and math.isnan(home_alt_m):
        return Rejected("no_home", f"{GLOBAL_INT}: altitude above home without a home position", statustext=None)
    alt = float(msg.alt)
    if math.isnan(alt):      # PX4: the NaN goes on as the down setpoint (altitude not controlled)
        north, east, _ = origin.to_local(lat_deg, lon_deg, origin.alt_m)
        return (float(north), float(east), math.nan)
    alt_amsl_m = alt + home_alt_m if frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT else alt
    north, east, down = origin.to_local(lat_deg, lon_deg, alt_amsl_m)
    return (float(north), float(east), float(down))


def thrust_body_of(msg) -> tuple[float, float, float]:
    """SET_ATTITUDE_TARGET.thrust_body (a MAVLink 2 extension pymavlink 2.4.50 does not decode) read
    from the frame's payload; zeros when absent (MAVLink 1, or trimmed trailing zeros)."""
    buf = bytes(msg.get_msgbuf())
    if not buf or buf[0] != V2_MARKER:
        return (0.0, 0.0, 0.0)
    return SET_ATTITUDE_TARGET_WIRE.unpack_from(full_payload(buf, SET_ATTITUDE_TARGET_WIRE))[-3:]


def from_attitude_target(msg, thrust_body=(0.0, 0.0, 0.0)) -> OffboardSetpoint | Rejected:
    """SET_ATTITUDE_TARGET (thrust_body: thrust_body_of(msg))."""
    m = msg.type_mask
    attitude = not m & mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
    roll = _masked(msg.body_roll_rate, m & mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE)
    pitch = _masked(msg.body_pitch_rate, m & mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE)
    yaw_rate = _masked(msg.body_yaw_rate, m & mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
    rates = not (m & mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                 or m & mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE)
    if not (attitude or rates):
        return Rejected("attitude_empty", f"{ATTITUDE} sets neither an attitude nor roll and pitch rates",
                        statustext=None)
    thrust = _thrust(msg, thrust_body)
    bad = _infinite(ATTITUDE, body_roll_rate=roll, body_pitch_rate=pitch, body_yaw_rate=yaw_rate, thrust=thrust)
    if bad is not None:
        return bad
    if math.isnan(thrust):
        return Rejected("thrust_nan", f"{ATTITUDE}: thrust is NaN")
    thrust = min(1.0, max(0.0, thrust))
    if attitude:
        q = tuple(float(c) for c in msg.q)
        if not all(math.isfinite(c) for c in q):
            return Rejected("quaternion", f"{ATTITUDE}: q {q} is not finite")
        problem = inner_loop_problem(q, NAN3, thrust)      # its norm (normalised by OffboardSetpoint)
        if problem is not None:
            return Rejected("quaternion", f"{ATTITUDE}: {problem}")
        return OffboardSetpoint(q_ned_frd=q, thrust=thrust, yawspeed_rad_s=yaw_rate)
    if math.isnan(roll) or math.isnan(pitch):
        return Rejected("rates_nan", f"{ATTITUDE}: body roll/pitch rate is NaN")
    return OffboardSetpoint(rate_frd_rad_s=(roll, pitch, 0.0 if math.isnan(yaw_rate) else yaw_rate), thrust=thrust)


def _thrust(msg, thrust_body) -> float:
    if msg.type_mask & ATTITUDE_TARGET_TYPEMASK_THRUST_BODY_SET:
        return -float(thrust_body[2])       # a multirotor's collective: body -z (PX4 fill_thrust)
    if msg.type_mask & mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE:
        return 0.0
    return float(msg.thrust)


__all__ = ["ATTITUDE", "GLOBAL_INT", "LOCAL_NED", "Rejected", "from_attitude_target", "from_global_int",
           "from_local_ned", "thrust_body_of"]
