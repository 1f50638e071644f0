"""The cruise speed of the auto tasks (a reposition, Return's cruise, a mission): MPC_XY_CRUISE
unless MAV_CMD_DO_CHANGE_SPEED or a reposition's ground speed set another. As PX4's Navigator
(navigator_main.cpp: DO_CHANGE_SPEED param2 > 0 sets the cruising speed, otherwise it is reset to
the default; a reposition with a speed sets it, one without keeps it in Hold and resets it when
entering Hold; the takeoff resets it, takeoff.cpp on_activation)."""
from __future__ import annotations

import math


def cruise_speed_problem(speed_m_s: float, max_m_s: float) -> str | None:
    """Why speed_m_s (m/s) cannot be the cruise speed, None if it can. NaN, -1 and 0 mean
    'back to MPC_XY_CRUISE' (MAVLink DO_CHANGE_SPEED: -1 no change / default)."""
    speed = float(speed_m_s)
    if math.isnan(speed) or speed in (-1.0, 0.0):
        return None
    if not math.isfinite(speed):
        return f"speed {speed} m/s is not finite"
    if speed < 0.0:
        return f"speed {speed:g} m/s is negative (-1 restores MPC_XY_CRUISE)"
    if speed > max_m_s:
        return f"speed {speed:.1f} m/s above MPC_XY_VEL_MAX {max_m_s:.1f} m/s"
    return None


def is_default_request(speed_m_s: float) -> bool:
    """NaN, or not above 0: the request restores MPC_XY_CRUISE (PX4: param2 > FLT_EPSILON sets)."""
    speed = float(speed_m_s)
    return not speed > 0.0
