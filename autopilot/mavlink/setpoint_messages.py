"""Setpoint and actuator messages, as PX4 streams them: POSITION_TARGET_LOCAL_NED (the position the
position controller is given, the velocity and acceleration setpoints it makes of it, the yaw and
yaw rate), POSITION_TARGET_GLOBAL_INT (the same position as latitude, longitude and altitude AMSL),
ATTITUDE_TARGET (the attitude, body-rate and thrust setpoints) and SERVO_OUTPUT_RAW (the actuator
commands as PWM).

Pure functions of SI values; the scaling of SERVO_OUTPUT_RAW follows PX4's default PWM range for
simulation: motors 1000..2000 us for 0..1, servos 1500 +- 500 us for -1..1 (PX4 PWM_MAIN_MIN /
PWM_MAIN_MAX defaults 1000 / 2000), an unused channel 0 ("not used", MAVLink SERVO_OUTPUT_RAW).
"""
from __future__ import annotations

import math
from typing import Sequence

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.units import deg_e7, ms_u32

# POSITION_TARGET_TYPEMASK bits (MAVLink common.xml)
IGNORE_POS = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
              | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
IGNORE_AXIS_POS = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE,
                   mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
IGNORE_AXIS_VEL = (mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE,
                   mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
IGNORE_AXIS_ACC = (mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE,
                   mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
IGNORE_VEL = IGNORE_AXIS_VEL[0] | IGNORE_AXIS_VEL[1] | IGNORE_AXIS_VEL[2]
IGNORE_ACCEL = IGNORE_AXIS_ACC[0] | IGNORE_AXIS_ACC[1] | IGNORE_AXIS_ACC[2]
NAN3 = (math.nan, math.nan, math.nan)
MOTOR_PWM_US = (1000.0, 2000.0)     # PWM at command 0 and 1 (PX4 PWM_MAIN_MIN / PWM_MAIN_MAX defaults)
SERVO_PWM_CENTRE_US, SERVO_PWM_HALF_RANGE_US = 1500.0, 500.0
SERVO_OUTPUT_CHANNELS = 16          # servo1_raw .. servo16_raw (MAVLink 2 extension fields included)


def _ignore_mask(pos_sp_ned_m, vel_sp_ned_m_s, acc_sp_ned_m_s2, yaw_sp_rad: float, yawspeed_rad_s: float) -> int:
    """POSITION_TARGET_TYPEMASK: the bit of every NaN field set."""
    mask = 0
    for axis in range(3):
        for values, bits in ((pos_sp_ned_m, IGNORE_AXIS_POS), (vel_sp_ned_m_s, IGNORE_AXIS_VEL),
                             (acc_sp_ned_m_s2, IGNORE_AXIS_ACC)):
            if math.isnan(values[axis]):
                mask |= bits[axis]
    if math.isnan(yaw_sp_rad):
        mask |= mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    if math.isnan(yawspeed_rad_s):
        mask |= mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    return mask


def position_target_local_ned(enc, t_us: int, pos_sp_ned_m: Sequence[float], vel_sp_ned_m_s: Sequence[float],
                              yaw_sp_rad: float, acc_sp_ned_m_s2: Sequence[float] = NAN3,
                              yawspeed_rad_s: float = math.nan):
    """The position controller's input and what it made of it: an axis whose position is NaN is
    under velocity control (its position bit ignored), one whose velocity is NaN too under
    acceleration control; NaN yaw / yaw rate: ignored. NaN values are sent as NaN, as PX4 does
    (PX4 streams/POSITION_TARGET_LOCAL_NED.hpp, from vehicle_local_position_setpoint)."""
    mask = _ignore_mask(pos_sp_ned_m, vel_sp_ned_m_s, acc_sp_ned_m_s2, yaw_sp_rad, yawspeed_rad_s)
    x, y, z = (float(v) for v in pos_sp_ned_m)
    vx, vy, vz = (float(v) for v in vel_sp_ned_m_s)
    ax, ay, az = (float(v) for v in acc_sp_ned_m_s2)
    return enc.position_target_local_ned_encode(ms_u32(t_us), mavlink.MAV_FRAME_LOCAL_NED, mask, x, y, z,
                                                vx, vy, vz, ax, ay, az, float(yaw_sp_rad), float(yawspeed_rad_s))


def position_target_global_int(enc, t_us: int, lat_deg: float, lon_deg: float, alt_amsl_m: float,
                               vel_sp_ned_m_s: Sequence[float], acc_sp_ned_m_s2: Sequence[float], yaw_sp_rad: float,
                               yawspeed_rad_s: float):
    """The position setpoint as lat/lon (degE7) and altitude AMSL, frame GLOBAL_INT, with the
    velocity, acceleration, yaw and yaw rate setpoints; type_mask 0 as PX4 sends it (PX4
    streams/POSITION_TARGET_GLOBAL_INT.hpp: NaN fields go as NaN)."""
    vx, vy, vz = (float(v) for v in vel_sp_ned_m_s)
    ax, ay, az = (float(v) for v in acc_sp_ned_m_s2)
    return enc.position_target_global_int_encode(ms_u32(t_us), mavlink.MAV_FRAME_GLOBAL_INT, 0, deg_e7(lat_deg),
                                                 deg_e7(lon_deg), float(alt_amsl_m), vx, vy, vz, ax, ay, az,
                                                 float(yaw_sp_rad), float(yawspeed_rad_s))


def attitude_target(enc, t_us: int, q_sp_ned_frd: Sequence[float], rate_sp_frd_rad_s: Sequence[float],
                    collective_thrust: float):
    """The attitude controller's setpoint: q [w, x, y, z] body FRD -> NED, body rates (rad/s),
    collective thrust 0..1."""
    p, q, r = (float(v) for v in rate_sp_frd_rad_s)
    return enc.attitude_target_encode(ms_u32(t_us), 0, [float(v) for v in q_sp_ned_frd], p, q, r,
                                      float(collective_thrust))


def pwm_us(kind: str, value: float) -> int:
    """One actuator command as PWM microseconds (see the module docstring)."""
    if not math.isfinite(value):
        return 0
    if kind == "motor":
        low, high = MOTOR_PWM_US
        return int(round(low + (high - low) * min(1.0, max(0.0, value))))
    return int(round(SERVO_PWM_CENTRE_US + SERVO_PWM_HALF_RANGE_US * min(1.0, max(-1.0, value))))


def servo_output_raw(enc, t_us: int, controls: Sequence[float], channel_kinds: dict[int, str]):
    """SERVO_OUTPUT_RAW port 0 from the 16 HIL_ACTUATOR_CONTROLS values; channel_kinds maps a
    control index to "motor" or "servo" (the airframe's channel table); other channels are 0."""
    raw = [pwm_us(channel_kinds[i], controls[i]) if i in channel_kinds else 0
           for i in range(SERVO_OUTPUT_CHANNELS)]
    return enc.servo_output_raw_encode(t_us & 0xFFFFFFFF, 0, *raw)
