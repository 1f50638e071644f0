"""SI -> MAVLink field scaling, the only place the protocol's integer units appear.

Each helper names its conversion, rounds to nearest and saturates to the field's integer
range so an out-of-range value can never raise inside the packer. NaN maps to the value the
caller gives as `unknown` (MAVLink's "not available" sentinel for that field).
"""
from __future__ import annotations

import math

INT16_MIN, INT16_MAX = -32768, 32767
UINT16_MAX = 65535
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


def _scaled(value: float, scale: float, lo: int, hi: int, unknown: int) -> int:
    if value != value:  # NaN
        return unknown
    x = value * scale
    if x >= hi:
        return hi
    if x <= lo:
        return lo
    return int(round(x))


def deg_e7(angle_deg: float) -> int:
    """Latitude/longitude in degrees -> int32 degE7."""
    return _scaled(angle_deg, 1e7, INT32_MIN, INT32_MAX, 0)


def mm(length_m: float) -> int:
    """Metres -> int32 millimetres (altitudes)."""
    return _scaled(length_m, 1e3, INT32_MIN, INT32_MAX, 0)


def mm_u32(length_m: float, unknown: int = 0) -> int:
    """Metres -> uint32 millimetres (accuracies such as GPS_RAW_INT.h_acc)."""
    return _scaled(length_m, 1e3, 0, 2**32 - 1, unknown)


def cm_s_i16(speed_m_s: float) -> int:
    """m/s -> int16 cm/s (GLOBAL_POSITION_INT.vx/vy/vz)."""
    return _scaled(speed_m_s, 100.0, INT16_MIN, INT16_MAX, 0)


def cm_s_u16(speed_m_s: float, unknown: int = UINT16_MAX) -> int:
    """m/s -> uint16 cm/s (GPS_RAW_INT.vel)."""
    return _scaled(speed_m_s, 100.0, 0, UINT16_MAX - 1, unknown)


def cdeg_heading(heading_rad: float) -> int:
    """Heading in radians (any range) -> uint16 centidegrees 0..35999, UINT16_MAX if unknown."""
    if heading_rad != heading_rad:
        return UINT16_MAX
    deg = math.degrees(heading_rad) % 360.0
    return int(round(deg * 100.0)) % 36000


def heading_deg_i16(heading_rad: float) -> int:
    """Heading in radians -> int16 whole degrees 0..359 (VFR_HUD.heading)."""
    if heading_rad != heading_rad:
        return 0
    return int(round(math.degrees(heading_rad) % 360.0)) % 360


def mv_u16(voltage_v: float) -> int:
    """Volts -> uint16 millivolts, UINT16_MAX if unknown (SYS_STATUS.voltage_battery)."""
    return _scaled(voltage_v, 1e3, 0, UINT16_MAX - 1, UINT16_MAX)


def ca_i16(current_a: float) -> int:
    """Amperes -> int16 centiamperes, -1 if unknown."""
    return _scaled(current_a, 100.0, -1, INT16_MAX, -1)


def percent_i8(fraction: float) -> int:
    """Fraction 0..1 -> int8 percent 0..100, rounded (PX4 BATTERY_STATUS.hpp roundf), -1 if unknown."""
    return _scaled(fraction, 100.0, 0, 100, -1)


def mah_i32(charge_mah: float) -> int:
    """mAh -> int32 mAh (BATTERY_STATUS.current_consumed), -1 if unknown."""
    return _scaled(charge_mah, 1.0, -1, INT32_MAX, -1)


def hj_i32(energy_j: float) -> int:
    """Joules -> int32 hectojoules (BATTERY_STATUS.energy_consumed), -1 if unknown."""
    return _scaled(energy_j, 0.01, -1, INT32_MAX, -1)


def s_i32_remaining(time_s: float) -> int:
    """Seconds -> int32 seconds, at least 1 (BATTERY_STATUS.time_remaining: 0 means unknown, as PX4
    sends it for NaN: BATTERY_STATUS.hpp max(time, 1))."""
    if not math.isfinite(time_s):
        return 0
    return max(1, min(INT32_MAX, int(time_s)))


def ms_u32(time_us: int) -> int:
    """Microseconds -> uint32 milliseconds since boot (wraps like a PX4 time_boot_ms)."""
    return (time_us // 1000) & 0xFFFFFFFF
