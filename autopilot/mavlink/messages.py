"""Builders for the messages the autopilot sends, from SI values.

Pure functions: SI numbers in (frames and units in the argument names), a pymavlink message
out. The integer scaling happens here, through the helpers of units.py. `enc` is any
pymavlink MAVLink object (used only for its *_encode constructors; packing, with the
sequence number and source ids, happens per endpoint).
"""
from __future__ import annotations

import math
import struct
from typing import Sequence

from pymavlink.dialects.v20 import common as mavlink

from contract.mavlink_framing import CRC_EXTRA_BYTES, ID_PROTOCOL_VERSION, pack_frame

from autopilot.mavlink.units import (
    INT16_MAX, UINT16_MAX, ca_i16, cdeg_heading, cm_s_i16, cm_s_u16, deg_e7, heading_deg_i16, hj_i32, mah_i32, mm,
    mm_u32, ms_u32, mv_u16, percent_i8, s_i32_remaining,
)

STATUSTEXT_CHUNK = 50   # characters per STATUSTEXT.text

MAV_TYPES = {  # airframe mav_type -> MAV_TYPE
    "QUADROTOR": mavlink.MAV_TYPE_QUADROTOR,
    "HEXAROTOR": mavlink.MAV_TYPE_HEXAROTOR,
    "OCTOROTOR": mavlink.MAV_TYPE_OCTOROTOR,
    "TRICOPTER": mavlink.MAV_TYPE_TRICOPTER,
}


def heartbeat(enc, mav_type: int, base_mode: int, custom_mode: int, system_status: int):
    return enc.heartbeat_encode(mav_type, mavlink.MAV_AUTOPILOT_PX4, base_mode, custom_mode, system_status)


def sys_status(enc, present: int, enabled: int, health: int, load_permille: int, voltage_v: float,
               current_a: float, remaining_frac: float, errors_comm: int):
    """SYS_STATUS; NaN battery figures are sent as MAVLink's unknowns (UINT16_MAX mV, -1 cA, -1 %)."""
    return enc.sys_status_encode(
        present & 0xFFFFFFFF, enabled & 0xFFFFFFFF, health & 0xFFFFFFFF,
        max(0, min(1000, load_permille)), mv_u16(voltage_v), ca_i16(current_a),
        percent_i8(remaining_frac), 0, min(errors_comm, UINT16_MAX), 0, 0, 0, 0,
    )


def extended_sys_state(enc, landed_state: int):
    return enc.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, landed_state)


def attitude(enc, t_us: int, roll_rad: float, pitch_rad: float, yaw_rad: float,
             omega_frd_rad_s: Sequence[float]):
    p, q, r = omega_frd_rad_s
    return enc.attitude_encode(ms_u32(t_us), roll_rad, pitch_rad, yaw_rad, p, q, r)


def attitude_quaternion(enc, t_us: int, q_ned_frd: Sequence[float], omega_frd_rad_s: Sequence[float]):
    w, x, y, z = q_ned_frd
    p, q, r = omega_frd_rad_s
    return enc.attitude_quaternion_encode(ms_u32(t_us), w, x, y, z, p, q, r, [0.0, 0.0, 0.0, 0.0])


def local_position_ned(enc, t_us: int, pos_ned_m: Sequence[float], vel_ned_m_s: Sequence[float]):
    x, y, z = pos_ned_m
    vx, vy, vz = vel_ned_m_s
    return enc.local_position_ned_encode(ms_u32(t_us), x, y, z, vx, vy, vz)


def global_position_int(enc, t_us: int, lat_deg: float, lon_deg: float, alt_amsl_m: float,
                        alt_above_home_m: float, vel_ned_m_s: Sequence[float], yaw_rad: float):
    vn, ve, vd = vel_ned_m_s
    return enc.global_position_int_encode(
        ms_u32(t_us), deg_e7(lat_deg), deg_e7(lon_deg), mm(alt_amsl_m), mm(alt_above_home_m),
        cm_s_i16(vn), cm_s_i16(ve), cm_s_i16(vd), cdeg_heading(yaw_rad),
    )


def gps_raw_int(enc, fix_time_us: int, fix_type: int, lat_deg: float, lon_deg: float, alt_amsl_m: float,
                vel_ned_m_s: Sequence[float], eph_m: float, epv_m: float, satellites: int):
    """GPS_RAW_INT; HDOP/VDOP are not modelled (UINT16_MAX), accuracies go to h_acc/v_acc."""
    vn, ve, _ = vel_ned_m_s
    ground_speed_m_s = math.hypot(vn, ve)
    cog = cdeg_heading(math.atan2(ve, vn)) if ground_speed_m_s > 0.0 else UINT16_MAX
    return enc.gps_raw_int_encode(
        fix_time_us, fix_type, deg_e7(lat_deg), deg_e7(lon_deg), mm(alt_amsl_m), UINT16_MAX, UINT16_MAX,
        cm_s_u16(ground_speed_m_s), cog, max(0, min(255, satellites)), 0, mm_u32(eph_m), mm_u32(epv_m),
        0, 0, 0,
    )


def home_position(enc, t_us: int, lat_deg: float, lon_deg: float, alt_amsl_m: float, pos_ned_m: Sequence[float]):
    x, y, z = pos_ned_m
    return enc.home_position_encode(
        deg_e7(lat_deg), deg_e7(lon_deg), mm(alt_amsl_m), x, y, z, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, t_us,
    )


def orbit_execution_status(enc, t_us: int, radius_m: float, lat_deg: float, lon_deg: float, alt_amsl_m: float):
    """ORBIT_EXECUTION_STATUS as PX4 streams it (streams/ORBIT_EXECUTION_STATUS.hpp): radius signed
    (+ clockwise), frame MAV_FRAME_GLOBAL (0), centre x/y degE7, z altitude AMSL m."""
    return enc.orbit_execution_status_encode(t_us, radius_m, mavlink.MAV_FRAME_GLOBAL, deg_e7(lat_deg),
                                             deg_e7(lon_deg), alt_amsl_m)


def vfr_hud(enc, vel_ned_m_s: Sequence[float], yaw_rad: float, throttle_frac: float, alt_amsl_m: float):
    """VFR_HUD; no airspeed sensor is modelled, so airspeed is reported as ground speed."""
    vn, ve, vd = vel_ned_m_s
    ground_speed_m_s = math.hypot(vn, ve)
    throttle_pct = 0 if throttle_frac != throttle_frac else int(round(100.0 * min(1.0, max(0.0, throttle_frac))))
    return enc.vfr_hud_encode(ground_speed_m_s, ground_speed_m_s, heading_deg_i16(yaw_rad), throttle_pct,
                              alt_amsl_m, -vd)


def altitude(enc, t_us: int, alt_amsl_m: float, alt_local_up_m: float, alt_above_home_m: float):
    nan = float("nan")
    return enc.altitude_encode(t_us, alt_amsl_m, alt_amsl_m, alt_local_up_m, alt_above_home_m, nan, nan)


def system_time(enc, unix_time_us: int, t_us: int):
    return enc.system_time_encode(unix_time_us, ms_u32(t_us))


BATTERY_CELL_SLOTS = 10        # BATTERY_STATUS.voltages[10]
BATTERY_EXT_CELL_SLOTS = 4     # BATTERY_STATUS.voltages_ext[4]: cells 11..14


def battery_status(enc, cell_voltage_v: float, cell_count: int, current_a: float, consumed_mah: float,
                   energy_consumed_j: float, remaining_frac: float, time_remaining_s: float, charge_state: int):
    """BATTERY_STATUS as PX4 streams it (mavlink/streams/BATTERY_STATUS.hpp): each of the cell_count
    cells at cell_voltage_v (mV; UINT16_MAX for absent cells in voltages, 0 for unused ones in
    voltages_ext), temperature unknown (INT16_MAX), battery function ALL, type LIPO; energy in hJ,
    time remaining in s (0 unknown)."""
    cell_mv = mv_u16(cell_voltage_v)
    voltages = [cell_mv if i < cell_count else UINT16_MAX for i in range(BATTERY_CELL_SLOTS)]
    voltages_ext = [cell_mv if BATTERY_CELL_SLOTS + i < cell_count else 0 for i in range(BATTERY_EXT_CELL_SLOTS)]
    return enc.battery_status_encode(
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, INT16_MAX, voltages,
        ca_i16(current_a), mah_i32(consumed_mah), hj_i32(energy_consumed_j), percent_i8(remaining_frac),
        s_i32_remaining(time_remaining_s), charge_state, voltages_ext, mavlink.MAV_BATTERY_MODE_UNKNOWN, 0,
    )


def statustext_chunks(enc, severity: int, text: str, text_id: int) -> list:
    """STATUSTEXT messages for `text`: one if it fits 50 characters, else numbered chunks."""
    raw = text.encode("utf-8", errors="replace")
    if len(raw) <= STATUSTEXT_CHUNK:
        return [enc.statustext_encode(severity, raw, 0, 0)]
    chunks = [raw[k:k + STATUSTEXT_CHUNK] for k in range(0, len(raw), STATUSTEXT_CHUNK)]
    return [enc.statustext_encode(severity, c, text_id & 0xFFFF, seq) for seq, c in enumerate(chunks)]


def command_ack(enc, command: int, result: int, target_system: int, target_component: int, progress: int = 0,
                result_param2: int = 0):
    return enc.command_ack_encode(command, result, progress, result_param2, target_system, target_component)


def autopilot_version(enc, capabilities: int, flight_sw_version: int, middleware_sw_version: int, uid: int):
    zeros8 = [0] * 8
    return enc.autopilot_version_encode(capabilities, flight_sw_version, middleware_sw_version, 0, 0, zeros8,
                                        zeros8, zeros8, 0, 0, uid, [0] * 18)


class ProtocolVersionMessage:
    """PROTOCOL_VERSION (id 300), which pymavlink's dialects lack; packed by hand.

    Wire layout (MAVLink common.xml): uint16 version, min_version, max_version, uint8[8]
    spec_version_hash, uint8[8] library_version_hash; CRC extra 217 (computed from that
    definition as mavgen does). We speak MAVLink 2 (200) and understand MAVLink 1 (100).
    """

    MSG_ID = ID_PROTOCOL_VERSION

    def get_msgId(self) -> int:
        return self.MSG_ID

    def get_type(self) -> str:
        return "PROTOCOL_VERSION"

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        payload = struct.pack("<HHH8s8s", 200, 100, 200, bytes(8), bytes(8))
        return pack_frame(mav.seq, mav.srcSystem, mav.srcComponent, self.MSG_ID, payload,
                          CRC_EXTRA_BYTES[self.MSG_ID])


def protocol_version(enc) -> ProtocolVersionMessage:
    return ProtocolVersionMessage()


def message_interval(enc, message_id: int, interval_us: int):
    return enc.message_interval_encode(message_id, interval_us)
