"""Packing of the simulator's outgoing HIL messages, with the unit conversions at the protocol edge.

Everything inside the simulator is SI (m, m/s, rad, rad/s); MAVLink's integer scalings (degE7,
mm, cm, cm/s, centidegrees, milli-g) happen only in the helpers below, each named for the
conversion it performs. HIL_SENSOR itself is already in SI-like units (m/s^2, rad/s, gauss,
hPa, degC), which the sensor suite produces directly.

`HilPacker` writes the MAVLink 2 frames of HIL_SENSOR, HIL_GPS and HIL_STATE_QUATERNION itself
(`FrameWriter`: pymavlink's struct of the message in wire order, trailing zero bytes trimmed,
CRC-16/MCRF4XX with the message's CRC extra, as pymavlink frames them: byte for byte the same
frames, in about a third of the time, 1.1 us for a HIL_SENSOR). COMMAND_ACK, rare, goes through
pymavlink.
"""

from __future__ import annotations

import math
import struct

from pymavlink.dialects.v20 import common as mavlink

from contract.mavlink_framing import V2_MARKER, crc16
from contract.physical_constants import STANDARD_GRAVITY_M_S2

# --- identity and protocol constants -------------------------------------------------------------
# PX4's simulators (Gazebo classic mavlink_interface, jMAVSim) send HIL messages as system 1,
# component 200 = MAV_COMP_ID_IMU; PX4's simulator module does not filter on either.
SIM_SYSTEM_ID = 1
SIM_COMPONENT_ID = mavlink.MAV_COMP_ID_IMU  # 200


# HIL_SENSOR.fields_updated (7167, bit 31 after a reset) is set by the sensor suite: sitl/sensors/samples.py

UINT16_UNKNOWN = 65535           # MAVLink "unknown" for eph, epv, vel, cog (HIL_GPS)
SATELLITES_UNKNOWN = 255         # MAVLink "unknown" for satellites_visible
GPS_YAW_NOT_AVAILABLE = 0        # HIL_GPS.yaw: 0 = not available, 36000 = north

_INT16_MIN, _INT16_MAX = -32768, 32767
_INT32_MIN, _INT32_MAX = -2**31, 2**31 - 1
_V2_START = bytes((V2_MARKER,))


# --- conversions (SI -> MAVLink integer units) ---------------------------------------------------
def _clamped_round(value: float, low: int, high: int, not_finite: int) -> int:
    if not math.isfinite(value):
        return not_finite
    scaled = round(value)
    return low if scaled < low else high if scaled > high else scaled


def deg_to_degE7(deg: float) -> int:
    """Degrees -> int32 degrees * 1e7 (lat/lon); non-finite -> 0."""
    return _clamped_round(deg * 1e7, _INT32_MIN, _INT32_MAX, 0)


def m_to_mm(m: float) -> int:
    """Metres -> int32 millimetres (altitude); non-finite -> 0."""
    return _clamped_round(m * 1000.0, _INT32_MIN, _INT32_MAX, 0)


def m_to_cm_u16(m: float) -> int:
    """Metres -> uint16 centimetres (HIL_GPS eph/epv), 0..65534; non-finite -> 65535 (unknown)."""
    return _clamped_round(m * 100.0, 0, UINT16_UNKNOWN - 1, UINT16_UNKNOWN)


def m_s_to_cm_s_i16(v_m_s: float) -> int:
    """m/s -> int16 cm/s (velocity components), saturating at +-327.67 m/s; non-finite -> 0."""
    return _clamped_round(v_m_s * 100.0, _INT16_MIN, _INT16_MAX, 0)


def m_s_to_cm_s_u16(v_m_s: float) -> int:
    """m/s -> uint16 cm/s (speeds), 0..65534; non-finite -> 65535 (unknown)."""
    return _clamped_round(v_m_s * 100.0, 0, UINT16_UNKNOWN - 1, UINT16_UNKNOWN)


def rad_to_cdeg_heading_u16(angle_rad: float) -> int:
    """Heading in rad -> uint16 centidegrees in [0, 35999] (HIL_GPS cog); non-finite -> 65535."""
    if not math.isfinite(angle_rad):
        return UINT16_UNKNOWN
    cdeg = round(math.degrees(angle_rad) * 100.0) % 36000
    return int(cdeg)


def m_s2_to_mg_i16(a_m_s2: float) -> int:
    """m/s^2 -> int16 milli-g (HIL_STATE_QUATERNION x/y/zacc), saturating; non-finite -> 0."""
    return _clamped_round(a_m_s2 * 1000.0 / STANDARD_GRAVITY_M_S2, _INT16_MIN, _INT16_MAX, 0)


# --- framing -------------------------------------------------------------------------------------
class FrameWriter:
    """Unsigned MAVLink 2 frames of one message type from its field values in wire order."""

    __slots__ = ("_pack", "_ids", "_crc_extra")

    def __init__(self, message_class, system_id: int, component_id: int):
        self._pack = message_class.unpacker.pack      # pymavlink's wire-order struct
        self._ids = bytes([system_id, component_id]) + message_class.id.to_bytes(3, "little")
        self._crc_extra = bytes([message_class.crc_extra])

    def frame(self, seq: int, *values) -> bytes:
        # MAVLink 2 drops trailing zero bytes of the payload, keeping at least one
        payload = self._pack(*values).rstrip(b"\0") or b"\0"
        body = bytes((len(payload), 0, 0, seq)) + self._ids + payload
        return _V2_START + body + struct.pack("<H", crc16(body, self._crc_extra))


# --- the packer ----------------------------------------------------------------------------------
class HilPacker:
    """Serialises the simulator's outgoing messages; one instance per HIL link.

    Each `pack_*` call serialises one MAVLink 2 frame with this link's running sequence number
    and returns the bytes.
    """

    def __init__(self, system_id: int = SIM_SYSTEM_ID, component_id: int = SIM_COMPONENT_ID):
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._sensor = FrameWriter(mavlink.MAVLink_hil_sensor_message, system_id, component_id)
        self._gps = FrameWriter(mavlink.MAVLink_hil_gps_message, system_id, component_id)
        self._state = FrameWriter(mavlink.MAVLink_hil_state_quaternion_message, system_id,
                                  component_id)
        self._ack = mavlink.MAVLink_command_ack_message(0, 0, 0, 0, 0, 0)

    def _next_seq(self) -> int:
        mav = self._mav
        seq = mav.seq
        mav.seq = (seq + 1) & 0xFF
        return seq

    def _frame(self, msg) -> bytes:
        mav = self._mav
        data = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        return data

    def pack_hil_sensor(self, sample, sensor_id: int = 0) -> bytes:
        """HIL_SENSOR from a sitl.sensors.HilSensorSample (already in HIL_SENSOR units and names:
        m/s^2, rad/s, gauss, hPa, m, degC; fields_updated carries bit 31 after a reset)."""
        return self._sensor.frame(
            self._next_seq(), sample.time_usec, sample.xacc, sample.yacc, sample.zacc,
            sample.xgyro, sample.ygyro, sample.zgyro, sample.xmag, sample.ymag, sample.zmag,
            sample.abs_pressure, sample.diff_pressure, sample.pressure_alt, sample.temperature,
            sample.fields_updated & 0xFFFFFFFF, sensor_id)

    def pack_hil_gps(self, gps, gps_id: int = 0) -> bytes:
        """HIL_GPS from a sitl.sensors.GpsSample (SI): time_usec, lat_deg, lon_deg, alt_m (MSL),
        vel_ned_m_s (3,), ground_speed_m_s, cog_rad, eph_m, epv_m, fix_type, satellites_visible."""
        vel = gps.vel_ned_m_s
        ground_speed_m_s = float(gps.ground_speed_m_s)
        # a course is meaningless when standing still; MAVLink's 65535 says "unknown"
        cog = rad_to_cdeg_heading_u16(gps.cog_rad) if ground_speed_m_s > 0.0 else UINT16_UNKNOWN
        return self._gps.frame(
            self._next_seq(), gps.time_usec, deg_to_degE7(gps.lat_deg), deg_to_degE7(gps.lon_deg),
            m_to_mm(gps.alt_m), m_to_cm_u16(gps.eph_m), m_to_cm_u16(gps.epv_m),
            m_s_to_cm_s_u16(ground_speed_m_s), m_s_to_cm_s_i16(float(vel[0])),
            m_s_to_cm_s_i16(float(vel[1])), m_s_to_cm_s_i16(float(vel[2])), cog,
            int(gps.fix_type), max(0, min(int(gps.satellites_visible), SATELLITES_UNKNOWN)),
            gps_id, GPS_YAW_NOT_AVAILABLE)

    def pack_hil_state_quaternion(self, t_us: int, truth, lat_deg: float, lon_deg: float,
                                  alt_m: float, ind_airspeed_m_s: float,
                                  true_airspeed_m_s: float) -> bytes:
        """HIL_STATE_QUATERNION (ground truth) from a dynamics Truth and its geodetic position."""
        qw, qx, qy, qz = truth.q_ned_frd.tolist()
        wx, wy, wz = truth.omega_frd_rad_s.tolist()
        vn, ve, vd = truth.vel_ned_m_s.tolist()
        fx, fy, fz = truth.specific_force_frd_m_s2.tolist()
        return self._state.frame(
            self._next_seq(), t_us, qw, qx, qy, qz, wx, wy, wz, deg_to_degE7(lat_deg),
            deg_to_degE7(lon_deg), m_to_mm(alt_m), m_s_to_cm_s_i16(vn), m_s_to_cm_s_i16(ve),
            m_s_to_cm_s_i16(vd), m_s_to_cm_s_u16(ind_airspeed_m_s),
            m_s_to_cm_s_u16(true_airspeed_m_s), m_s2_to_mg_i16(fx), m_s2_to_mg_i16(fy),
            m_s2_to_mg_i16(fz))

    def pack_command_ack(self, command: int, result: int, target_system: int,
                         target_component: int) -> bytes:
        """COMMAND_ACK for a COMMAND_LONG received from the autopilot."""
        m = self._ack
        m.command = command
        m.result = result
        m.progress = 0
        m.result_param2 = 0
        m.target_system = target_system
        m.target_component = target_component
        return self._frame(m)
