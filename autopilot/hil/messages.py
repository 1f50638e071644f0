"""The autopilot's side of PX4's simulator messages: unit conversions and packing.

HIL_SENSOR and HIL_GPS come in (MAVLink units converted to SI here, in helpers named for the
conversion); HEARTBEAT, HIL_ACTUATOR_CONTROLS and COMMAND_LONG(SET_MESSAGE_INTERVAL) go out,
filled as PX4's SimulatorMavlink fills them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from autopilot.hil.frames import ActuatorPacker
from contract.physical_constants import STANDARD_GRAVITY_M_S2

# HIL_ACTUATOR_CONTROLS.mode bits as PX4 sets them (SimulatorMavlink: mode_flag_custom = 1,
# mode_flag_armed = 128, i.e. MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and MAV_MODE_FLAG_SAFETY_ARMED).
MODE_FLAG_CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
MODE_FLAG_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
FLAGS_LOCKSTEP = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP     # bit 0
UINT16_UNKNOWN = 65535       # HIL_GPS eph/epv/vel/cog "unknown"
UINT8_UNKNOWN = 255          # HIL_GPS satellites_visible "unknown"


# ---------------------------------------------------------------- unit conversions (MAVLink -> SI)
def deg_from_deg_e7(value_deg_e7: int) -> float:
    return value_deg_e7 * 1e-7


def m_from_mm(value_mm: int) -> float:
    return value_mm * 1e-3


def m_s_from_cm_s(value_cm_s: int) -> float:
    return value_cm_s * 1e-2


def m_from_cm_accuracy(value_cm: int) -> float:
    """HIL_GPS eph/epv (cm, uint16; 65535 = unknown -> NaN)."""
    return math.nan if value_cm >= UINT16_UNKNOWN else value_cm * 1e-2


def m_s2_from_milli_g(value_mg: int) -> float:
    """HIL_STATE_QUATERNION x/y/zacc (mG) -> m/s^2."""
    return value_mg * 1e-3 * STANDARD_GRAVITY_M_S2   # 1 g of the milli-g unit


def satellites_from_field(value: int) -> int:
    """HIL_GPS satellites_visible (255 = unknown -> -1)."""
    return -1 if value >= UINT8_UNKNOWN else int(value)


@dataclass(frozen=True)
class GpsFix:
    """One HIL_GPS in SI units (what app.gps holds for the MAVLink GPS_RAW_INT stream)."""
    time_us: int                                  # simulation time it arrived at
    fix_type: int                                 # GPS_FIX_TYPE
    lat_deg: float
    lon_deg: float
    alt_m: float                                  # AMSL
    vel_ned_m_s: tuple[float, float, float]
    eph_m: float                                  # NaN when unknown
    epv_m: float
    satellites: int                               # -1 when unknown


def gps_fix_from_hil_gps(msg, t_us: int) -> GpsFix:
    return GpsFix(
        time_us=int(t_us), fix_type=int(msg.fix_type),
        lat_deg=deg_from_deg_e7(msg.lat), lon_deg=deg_from_deg_e7(msg.lon), alt_m=m_from_mm(msg.alt),
        vel_ned_m_s=(m_s_from_cm_s(msg.vn), m_s_from_cm_s(msg.ve), m_s_from_cm_s(msg.vd)),
        eph_m=m_from_cm_accuracy(msg.eph), epv_m=m_from_cm_accuracy(msg.epv),
        satellites=satellites_from_field(msg.satellites_visible))


@dataclass(frozen=True)
class GroundTruth:
    """One HIL_STATE_QUATERNION in SI units (used with --use-ground-truth)."""
    time_usec: int
    q_ned_frd: tuple[float, float, float, float]  # [w, x, y, z]
    omega_frd_rad_s: tuple[float, float, float]
    lat_deg: float
    lon_deg: float
    alt_m: float                                  # AMSL
    vel_ned_m_s: tuple[float, float, float]
    accel_frd_m_s2: tuple[float, float, float]


def ground_truth_from_hil_state(msg) -> GroundTruth:
    q = msg.attitude_quaternion
    return GroundTruth(
        time_usec=int(msg.time_usec), q_ned_frd=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
        omega_frd_rad_s=(float(msg.rollspeed), float(msg.pitchspeed), float(msg.yawspeed)),
        lat_deg=deg_from_deg_e7(msg.lat), lon_deg=deg_from_deg_e7(msg.lon), alt_m=m_from_mm(msg.alt),
        vel_ned_m_s=(m_s_from_cm_s(msg.vx), m_s_from_cm_s(msg.vy), m_s_from_cm_s(msg.vz)),
        accel_frd_m_s2=(m_s2_from_milli_g(msg.xacc), m_s2_from_milli_g(msg.yacc), m_s2_from_milli_g(msg.zacc)))


# ---------------------------------------------------------------- outgoing
class HilPacker:
    """Packs the autopilot's messages to the simulator with its own MAVLink sequence numbers
    (one counter for every message of the link)."""

    def __init__(self, system_id: int, component_id: int, mav_type: int) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._mav_type = mav_type
        self._actuators = ActuatorPacker(self._mav, system_id, component_id)

    def _packed(self, msg) -> bytes:
        mav = self._mav
        data = msg.pack(mav)            # pymavlink stamps mav.seq but does not advance it
        mav.seq = (mav.seq + 1) % 256
        return data

    def heartbeat(self, armed: bool, custom_mode: int = 0) -> bytes:
        """HEARTBEAT as PX4's SimulatorMavlink sends it: autopilot PX4, base mode with the armed bit."""
        base = MODE_FLAG_CUSTOM | (MODE_FLAG_ARMED if armed else 0)
        state = mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY
        return self._packed(self._mav.heartbeat_encode(self._mav_type, mavlink.MAV_AUTOPILOT_PX4, base, custom_mode,
                                                       state))

    def actuator_controls(self, time_usec: int, controls16, armed: bool) -> memoryview:
        """HIL_ACTUATOR_CONTROLS answering the HIL_SENSOR of time_usec (lockstep flag set): a view
        of one reused buffer, valid until the next call (hil_frames.ActuatorPacker)."""
        mode = MODE_FLAG_CUSTOM | (MODE_FLAG_ARMED if armed else 0)
        return self._actuators.pack(time_usec, controls16, mode, FLAGS_LOCKSTEP)

    def set_message_interval(self, message_id: int, interval_us: int) -> bytes:
        """COMMAND_LONG MAV_CMD_SET_MESSAGE_INTERVAL (param1 message id, param2 interval in us)."""
        return self._packed(self._mav.command_long_encode(
            0, 0, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
            float(message_id), float(interval_us), 0.0, 0.0, 0.0, 0.0, 0.0))
