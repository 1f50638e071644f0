"""Moving targets ("carrots"): how the vertical tasks (takeoff, Return's climb and descent)
lead the vehicle toward a target (pure math, NED m), and where a moving vehicle comes to rest.

A carrot carries a velocity feed-forward, slows down to stop at its target braking at a given
deceleration (the caller's MPC_ACC_* parameter), and never runs more than CARROT_LEAD_M ahead of
the vehicle, so a slow vehicle is led, not dragged. A hold captures the stopping point of the
current motion (PX4 Navigator::calculate_breaking_stop holds where a braking vehicle comes to
rest). Horizontal flights to a point use the smooth paths of path_smoothing.py instead.
"""
from __future__ import annotations

import math

# Our choices (not PX4 values):
CARROT_LEAD_M = 2.0            # how far a moving target may run ahead of the vehicle, m
YAW_TOWARD_HOME_MIN_DIST_M = 5.0  # Return (and a reposition) turns the nose toward its target only beyond this distance, m


def stopping_point(pos_ned_m, vel_ned_m_s, decel_m_s2: float) -> tuple[float, float, float]:
    """Where a vehicle at pos with velocity vel comes to rest braking at decel_m_s2 on each axis
    (the tasks pass MPC_ACC_HOR)."""
    out = []
    for p, v in zip(pos_ned_m, vel_ned_m_s):
        v = v if math.isfinite(v) else 0.0
        out.append(p + v * abs(v) / (2.0 * decel_m_s2))
    return out[0], out[1], out[2]


def approach_speed_m_s(speed_m_s: float, remaining_m: float, decel_m_s2: float) -> float:
    """Cruise speed capped so a target moving at it can stop at decel_m_s2 in remaining_m."""
    return min(speed_m_s, math.sqrt(2.0 * decel_m_s2 * max(0.0, remaining_m)))


def advance_1d(carrot: float, target: float, step: float, vehicle: float, lead: float) -> float:
    """Move carrot toward target by step, never more than lead ahead of the vehicle."""
    if carrot < target:
        nxt = min(target, carrot + step, vehicle + lead)
        return max(carrot, nxt) if nxt >= carrot else carrot
    if carrot > target:
        nxt = max(target, carrot - step, vehicle - lead)
        return min(carrot, nxt) if nxt <= carrot else carrot
    return carrot
