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


def advance_2d(cn, ce, tn, te, speed, dt_s, vn_pos, ve_pos, lead):
    """Move a 2-D carrot toward (tn, te) at speed, at most lead ahead of the vehicle.

    Returns the new carrot and the feed-forward velocity (zero once the carrot is at the target).
    """
    dn, de = tn - cn, te - ce
    dist = math.hypot(dn, de)
    if dist <= 1e-9:
        return tn, te, 0.0, 0.0
    un, ue = dn / dist, de / dist
    step = speed * dt_s
    # Lead limit: the carrot stays within `lead` of the vehicle's projection on the path.
    ahead = (cn - vn_pos) * un + (ce - ve_pos) * ue
    step = max(0.0, min(step, lead - ahead))
    if step >= dist:
        return tn, te, 0.0, 0.0
    return cn + un * step, ce + ue * step, un * speed, ue * speed


def advance_3d(carrot, target, speed_xy_m_s: float, up_m_s: float, down_m_s: float, dt_s: float,
               pos_ned_m, decel_xy_m_s2: float, decel_z_m_s2: float) -> tuple[float, float, float]:
    """Move carrot (NED m, a list, in place) toward target: horizontally at speed_xy_m_s, vertically
    at up_m_s / down_m_s, each slowing to stop at the target (braking at decel_xy_m_s2 /
    decel_z_m_s2), at most CARROT_LEAD_M ahead of the vehicle. Returns the feed-forward velocity
    (NED m/s; 0 on an axis that got there)."""
    t, k = target, carrot
    speed = approach_speed_m_s(speed_xy_m_s, math.hypot(t[0] - k[0], t[1] - k[1]), decel_xy_m_s2)
    kn, ke, vn, ve = advance_2d(k[0], k[1], t[0], t[1], speed, dt_s, pos_ned_m[0], pos_ned_m[1], CARROT_LEAD_M)
    climbing = t[2] < k[2]
    vz = approach_speed_m_s(up_m_s if climbing else down_m_s, abs(t[2] - k[2]), decel_z_m_s2)
    kd = advance_1d(k[2], t[2], vz * dt_s, pos_ned_m[2], CARROT_LEAD_M)
    k[0], k[1], k[2] = kn, ke, kd
    vd = 0.0 if kd == t[2] else (-vz if climbing else vz)
    return vn, ve, vd
