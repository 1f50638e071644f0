"""Setpoint and actuator messages, as PX4 streams them: POSITION_TARGET_LOCAL_NED (the position /
velocity / yaw the position controller is given), ATTITUDE_TARGET (the attitude, body-rate and
thrust setpoints it produces) and SERVO_OUTPUT_RAW (the actuator commands as PWM).

Pure functions of SI values; the scaling of SERVO_OUTPUT_RAW follows PX4's default PWM range for
simulation: motors 1000..2000 us for 0..1, servos 1500 +- 500 us for -1..1 (PX4 PWM_MAIN_MIN /
PWM_MAIN_MAX defaults 1000 / 2000), an unused channel 0 ("not used", MAVLink SERVO_OUTPUT_RAW).
"""
from __future__ import annotations

import math
from typing import Sequence

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.units import ms_u32

# POSITION_TARGET_TYPEMASK bits (MAVLink common.xml)
IGNORE_POS = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
              | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
IGNORE_AXIS_POS = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE,
                   mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
IGNORE_AXIS_VEL = (mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE, mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE,
                   mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
IGNORE_ACCEL = (mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
                | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
MOTOR_PWM_US = (1000.0, 2000.0)     # PWM at command 0 and 1 (PX4 PWM_MAIN_MIN / PWM_MAIN_MAX defaults)
SERVO_PWM_CENTRE_US, SERVO_PWM_HALF_RANGE_US = 1500.0, 500.0
SERVO_OUTPUT_CHANNELS = 16          # servo1_raw .. servo16_raw (MAVLink 2 extension fields included)


def position_target_local_ned(enc, t_us: int, pos_sp_ned_m: Sequence[float], vel_sp_ned_m_s: Sequence[float],
                              yaw_sp_rad: float):
    """The position controller's input: an axis whose position is NaN is under velocity control
    (its position bit ignored); NaN yaw: yaw ignored (held). NaN values are sent as NaN, as PX4 does."""
    mask = IGNORE_ACCEL | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    for axis in range(3):
        if math.isnan(pos_sp_ned_m[axis]):
            mask |= IGNORE_AXIS_POS[axis]
        if math.isnan(vel_sp_ned_m_s[axis]):
            mask |= IGNORE_AXIS_VEL[axis]
    if math.isnan(yaw_sp_rad):
        mask |= mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    x, y, z = (float(v) for v in pos_sp_ned_m)
    vx, vy, vz = (float(v) for v in vel_sp_ned_m_s)
    return enc.position_target_local_ned_encode(ms_u32(t_us), mavlink.MAV_FRAME_LOCAL_NED, mask, x, y, z,
                                                vx, vy, vz, math.nan, math.nan, math.nan, float(yaw_sp_rad),
                                                math.nan)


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
