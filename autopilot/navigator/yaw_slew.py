"""The yaw setpoint of the auto tasks, moved toward the heading they want at a bounded rate.

PX4 limits the rate of change of every auto task's yaw setpoint to MPC_YAWRAUTO_MAX
(src/modules/flight_mode_manager/tasks/Auto/FlightTaskAuto.cpp _limitYawRate) and flies the
rate it moves at as a yaw-rate feed-forward, low-pass filtered with a 0.2 s time constant
(_yawspeed_filter.setParameters(_deltatime, .2f)). Without it a new heading is a step the
attitude controller takes at MC_YAWRATE_MAX, which costs roll and pitch authority mid-manoeuvre.
"""
from __future__ import annotations

import math

# PX4 MPC_YAWRAUTO_MAX (src/modules/mc_pos_control/multicopter_autonomous_params.yaml, default
# 60 deg/s); this stack has no such parameter, so the default is used.
YAW_SLEW_RAD_S = math.radians(60.0)
YAWSPEED_FILTER_TAU_S = 0.2     # PX4 FlightTaskAuto _yawspeed_filter time constant


def wrap_pi(angle_rad: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


class YawSlew:
    """yaw_sp_rad follows a target heading by at most rate_rad_s; yawspeed_rad_s is its filtered
    rate of change, the feed-forward (0 while it stands still). NaN yaw_sp_rad: not started."""

    def __init__(self, rate_rad_s: float = YAW_SLEW_RAD_S) -> None:
        self.rate_rad_s = rate_rad_s
        self.yaw_sp_rad = math.nan
        self.yawspeed_rad_s = 0.0

    def reset(self, yaw_rad: float) -> None:
        """Start from yaw_rad (NaN: from whatever the next update is given) at rest."""
        self.yaw_sp_rad = float(yaw_rad)
        self.yawspeed_rad_s = 0.0

    def update(self, target_rad: float, dt_s: float, vehicle_yaw_rad: float = math.nan) -> float:
        """One step of dt_s toward target_rad; the new setpoint. Not started: from vehicle_yaw_rad
        (NaN: the target itself). NaN target: uncontrolled, NaN (the slew starts again next time)."""
        if not math.isfinite(target_rad):
            self.reset(math.nan)
            return math.nan
        last = self.yaw_sp_rad
        if not math.isfinite(last):
            last = vehicle_yaw_rad if math.isfinite(vehicle_yaw_rad) else target_rad
        step = self.rate_rad_s * dt_s
        delta = max(-step, min(step, wrap_pi(target_rad - last)))
        self.yaw_sp_rad = wrap_pi(last + delta)
        if dt_s > 0.0:
            alpha = dt_s / (dt_s + YAWSPEED_FILTER_TAU_S)
            self.yawspeed_rad_s += alpha * (delta / dt_s - self.yawspeed_rad_s)
        return self.yaw_sp_rad
