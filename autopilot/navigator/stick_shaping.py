"""Stick shaping of the manual modes: PX4's deadzone, expo and super-expo curves (mathlib
math/Functions.hpp), the throttle curve of Stabilized (mc_att_control_main.cpp throttle_curve), and
the tilt of Stabilized from the roll and pitch sticks (mc_att_control_main.cpp
generate_attitude_setpoint). Pure functions on floats; sticks in PX4's manual_control_setpoint
convention, each in [-1, 1] (throttle -1 at the bottom, 0 centred, 1 at the top).
"""
from __future__ import annotations

import math

DEADZONE_MAX = 0.99          # PX4 math::deadzone constrains the deadzone to [0, 0.99]
SUPEREXPO_MAX = 0.99         # PX4 math::superexpo constrains the super-expo factor to [0, 0.99]


def _clamp(value: float, low: float, high: float) -> float:
    return min(high, max(low, value))


def deadzone(value: float, dz: float) -> float:
    """0 within +-dz, rescaled linearly to reach +-1 at the ends (input clamped to [-1, 1])."""
    x = _clamp(value, -1.0, 1.0)
    dz = _clamp(dz, 0.0, DEADZONE_MAX)
    if abs(x) <= dz:
        return 0.0
    return (x - math.copysign(dz, x)) / (1.0 - dz)


def expo(value: float, e: float) -> float:
    """(1 - e) x + e x^3 (input clamped to [-1, 1], e to [0, 1]): 0 linear, 1 cubic."""
    x = _clamp(value, -1.0, 1.0)
    e = _clamp(e, 0.0, 1.0)
    return (1.0 - e) * x + e * x * x * x


def expo_deadzone(value: float, e: float, dz: float) -> float:
    return expo(deadzone(value, dz), e)


def superexpo(value: float, e: float, g: float) -> float:
    """expo(x, e) (1 - g) / (1 - |x| g): a flat centre and a steep end (ACRO's rate curve)."""
    x = _clamp(value, -1.0, 1.0)
    g = _clamp(g, 0.0, SUPEREXPO_MAX)
    return expo(x, e) * (1.0 - g) / (1.0 - abs(x) * g)


def throttle_curve(throttle: float, minimum: float, hover: float, maximum: float, linear: bool) -> float:
    """Collective thrust (0..1) of a throttle stick in [-1, 1]: MPC_THR_CURVE 0 (linear=False) runs
    minimum -> hover over the lower half and hover -> maximum over the upper half; 1 (linear) runs
    minimum -> maximum over the whole stick."""
    t = _clamp(throttle, -1.0, 1.0)
    if linear:
        return minimum + (t + 1.0) * 0.5 * (maximum - minimum)
    if t <= 0.0:
        return minimum + (t + 1.0) * (hover - minimum)
    return hover + t * (maximum - hover)


def limit_unit_length(x: float, y: float) -> tuple[float, float]:
    """(x, y) scaled down to length 1 when longer (PX4 Sticks::limitStickUnitLengthXY)."""
    n = math.hypot(x, y)
    return (x / n, y / n) if n > 1.0 else (x, y)


def rotate_by_yaw(forward: float, right: float, yaw_rad: float) -> tuple[float, float]:
    """A heading-frame vector (forward, right) in NED north, east (PX4 Sticks::rotateIntoHeadingFrameXY)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return c * forward - s * right, s * forward + c * right


def tilt_quaternion(pitch_stick: float, roll_stick: float, tilt_max_rad: float,
                    yaw_sp_rad: float) -> tuple[float, float, float, float]:
    """q_ned_frd [w, x, y, z] of Stabilized: the vehicle tilts toward the stick direction by
    |stick| tilt_max (at most tilt_max), about the horizontal axis (roll, -pitch) of the axis-angle
    vector, and heads yaw_sp_rad plus the small yaw that axis-angle tilt carries (PX4 builds the
    quaternion from the axis angle, takes its Euler angles and adds the yaw setpoint to their yaw)."""
    vx, vy = roll_stick * tilt_max_rad, -pitch_stick * tilt_max_rad
    norm = math.hypot(vx, vy)
    if norm > tilt_max_rad:
        vx, vy = vx * tilt_max_rad / norm, vy * tilt_max_rad / norm
        norm = tilt_max_rad
    if norm > 0.0:
        s = math.sin(norm / 2.0) / norm
        q_tilt = (math.cos(norm / 2.0), vx * s, vy * s, 0.0)
    else:
        q_tilt = (1.0, 0.0, 0.0, 0.0)
    roll, pitch, yaw = _euler_zyx(q_tilt)
    return _from_euler_zyx(roll, pitch, yaw_sp_rad + yaw)


def _euler_zyx(q) -> tuple[float, float, float]:
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(_clamp(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def _from_euler_zyx(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)
