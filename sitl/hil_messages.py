"""Packing of the simulator's outgoing HIL messages, with the unit conversions at the protocol edge.

Everything inside the simulator is SI (m, m/s, rad, rad/s); MAVLink's integer scalings (degE7,
mm, cm, cm/s, centidegrees, milli-g) happen only in the helpers below, each named for the
conversion it performs. HIL_SENSOR itself is already in SI-like units (m/s^2, rad/s, gauss,
hPa, degC), which the sensor suite produces directly.

`HilPacker` owns one pymavlink encoder (MAVLink 2, common dialect) and one reusable message object
per outgoing message type: packing sets the fields in place and serialises, so the hot path does
not build message objects (pymavlink packs a HIL_SENSOR in about 3-4 us).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

# --- identity and protocol constants -------------------------------------------------------------
# PX4's simulators (Gazebo classic mavlink_interface, jMAVSim) send HIL messages as system 1,
# component 200 = MAV_COMP_ID_IMU; PX4's simulator module does not filter on either.
SIM_SYSTEM_ID = 1
SIM_COMPONENT_ID = mavlink.MAV_COMP_ID_IMU  # 200

SENSOR_RATE_HZ = 250          # HIL_SENSOR rate of PX4's simulators (Gazebo classic IMU 250 Hz)
SENSOR_PERIOD_US = 1_000_000 // SENSOR_RATE_HZ  # 4000 us

# HIL_SENSOR.fields_updated (7167, bit 31 after a reset) is set by the sensor suite: sitl/sensors/samples.py

UINT16_UNKNOWN = 65535           # MAVLink "unknown" for eph, epv, vel, cog (HIL_GPS)
SATELLITES_UNKNOWN = 255         # MAVLink "unknown" for satellites_visible
GPS_YAW_NOT_AVAILABLE = 0        # HIL_GPS.yaw: 0 = not available, 36000 = north
STANDARD_GRAVITY_M_S2 = 9.80665  # CGPM 1901 standard gravity; 1 g for the milli-g conversion

_INT16_MIN, _INT16_MAX = -32768, 32767
_INT32_MIN, _INT32_MAX = -2**31, 2**31 - 1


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


# --- the packer ----------------------------------------------------------------------------------
class HilPacker:
    """Serialises the simulator's outgoing messages; one instance per HIL link.

    Each `pack_*` call fills a reused pymavlink message object, serialises it as a MAVLink 2 frame
    with this link's running sequence number and returns the bytes.
    """

    def __init__(self, system_id: int = SIM_SYSTEM_ID, component_id: int = SIM_COMPONENT_ID):
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._sensor = mavlink.MAVLink_hil_sensor_message(
            0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0)
        self._gps = mavlink.MAVLink_hil_gps_message(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
        self._state = mavlink.MAVLink_hil_state_quaternion_message(
            0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
        self._ack = mavlink.MAVLink_command_ack_message(0, 0, 0, 0, 0, 0)

    def _frame(self, msg) -> bytes:
        mav = self._mav
        data = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        return data

    def pack_hil_sensor(self, sample, sensor_id: int = 0) -> bytes:
        """HIL_SENSOR from a sitl.sensors.HilSensorSample (already in HIL_SENSOR units and names:
        m/s^2, rad/s, gauss, hPa, m, degC; fields_updated carries bit 31 after a reset)."""
        m = self._sensor
        m.time_usec = sample.time_usec
        m.xacc, m.yacc, m.zacc = sample.xacc, sample.yacc, sample.zacc
        m.xgyro, m.ygyro, m.zgyro = sample.xgyro, sample.ygyro, sample.zgyro
        m.xmag, m.ymag, m.zmag = sample.xmag, sample.ymag, sample.zmag
        m.abs_pressure = sample.abs_pressure
        m.diff_pressure = sample.diff_pressure
        m.pressure_alt = sample.pressure_alt
        m.temperature = sample.temperature
        m.fields_updated = sample.fields_updated & 0xFFFFFFFF
        m.id = sensor_id
        return self._frame(m)

    def pack_hil_gps(self, gps, gps_id: int = 0) -> bytes:
        """HIL_GPS from a sitl.sensors.GpsSample (SI): time_usec, lat_deg, lon_deg, alt_m (MSL),
        vel_ned_m_s (3,), ground_speed_m_s, cog_rad, eph_m, epv_m, fix_type, satellites_visible."""
        m = self._gps
        vel = gps.vel_ned_m_s
        ground_speed_m_s = float(gps.ground_speed_m_s)
        m.time_usec = gps.time_usec
        m.fix_type = int(gps.fix_type)
        m.lat = deg_to_degE7(gps.lat_deg)
        m.lon = deg_to_degE7(gps.lon_deg)
        m.alt = m_to_mm(gps.alt_m)
        m.eph = m_to_cm_u16(gps.eph_m)
        m.epv = m_to_cm_u16(gps.epv_m)
        m.vel = m_s_to_cm_s_u16(ground_speed_m_s)
        m.vn = m_s_to_cm_s_i16(float(vel[0]))
        m.ve = m_s_to_cm_s_i16(float(vel[1]))
        m.vd = m_s_to_cm_s_i16(float(vel[2]))
        # a course is meaningless when standing still; MAVLink's 65535 says "unknown"
        m.cog = rad_to_cdeg_heading_u16(gps.cog_rad) if ground_speed_m_s > 0.0 else UINT16_UNKNOWN
        m.satellites_visible = max(0, min(int(gps.satellites_visible), SATELLITES_UNKNOWN))
        m.id = gps_id
        m.yaw = GPS_YAW_NOT_AVAILABLE
        return self._frame(m)

    def pack_hil_state_quaternion(self, t_us: int, truth, lat_deg: float, lon_deg: float,
                                  alt_m: float, ind_airspeed_m_s: float,
                                  true_airspeed_m_s: float) -> bytes:
        """HIL_STATE_QUATERNION (ground truth) from a dynamics Truth and its geodetic position."""
        m = self._state
        q = truth.q_ned_frd
        w = truth.omega_frd_rad_s
        v = truth.vel_ned_m_s
        f = truth.specific_force_frd_m_s2
        m.time_usec = t_us
        aq = m.attitude_quaternion
        aq[0], aq[1], aq[2], aq[3] = float(q[0]), float(q[1]), float(q[2]), float(q[3])
        m.rollspeed, m.pitchspeed, m.yawspeed = float(w[0]), float(w[1]), float(w[2])
        m.lat = deg_to_degE7(lat_deg)
        m.lon = deg_to_degE7(lon_deg)
        m.alt = m_to_mm(alt_m)
        m.vx = m_s_to_cm_s_i16(float(v[0]))
        m.vy = m_s_to_cm_s_i16(float(v[1]))
        m.vz = m_s_to_cm_s_i16(float(v[2]))
        m.ind_airspeed = m_s_to_cm_s_u16(ind_airspeed_m_s)
        m.true_airspeed = m_s_to_cm_s_u16(true_airspeed_m_s)
        m.xacc = m_s2_to_mg_i16(float(f[0]))
        m.yacc = m_s2_to_mg_i16(float(f[1]))
        m.zacc = m_s2_to_mg_i16(float(f[2]))
        return self._frame(m)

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
