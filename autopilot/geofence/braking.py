"""How far a multicopter travels before it stands still: PX4's breach prediction distances.

PX4 (src/modules/navigator/GeofenceBreachAvoidance/geofence_breach_avoidance.cpp) predicts with
its jerk-limited velocity smoothing (src/lib/motion_planning/VelocitySmoothing.cpp): the
vehicle is assumed still accelerating at max(MPC_ACC_HOR, MPC_ACC_HOR_MAX) when it starts to
brake, the acceleration then swings at MPC_JERK_AUTO to -MPC_ACC_HOR and back to zero as the
speed reaches zero; to that distance it adds the distance flown until the next check. The
minimum distance it keeps from a fence is twice the distance braking from standstill. The
vertical distances are the same with MPC_ACC_UP_MAX / MPC_ACC_DOWN_MAX. Pure math, m and m/s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

_EPS = 1.1920929e-07    # FLT_EPSILON, as VelocitySmoothing compares


@dataclass(frozen=True)
class BrakingLimits:
    acc_hor_m_s2: float        # MPC_ACC_HOR
    acc_hor_max_m_s2: float    # MPC_ACC_HOR_MAX
    jerk_m_s3: float           # MPC_JERK_AUTO
    acc_up_m_s2: float         # MPC_ACC_UP_MAX
    acc_down_m_s2: float       # MPC_ACC_DOWN_MAX
    check_period_s: float      # time until the next check (PX4: GEOFENCE_CHECK_INTERVAL_US 200 ms)


def braking_distance_m(speed_m_s: float, accel_m_s2: float, accel_max_m_s2: float, jerk_m_s3: float) -> float:
    """Distance to a stop from speed_m_s (>= 0) and a current acceleration along the motion,
    jerk- and acceleration-limited (VelocitySmoothing to velocity 0, minimum time, evaluated at
    its total time)."""
    v0, a0 = speed_m_s, accel_m_s2
    vel_zero_acc = v0
    if abs(a0) > _EPS:                       # computeVelAtZeroAcc
        j_zero = -math.copysign(jerk_m_s3, a0)
        t_zero = -a0 / j_zero
        vel_zero_acc = v0 + a0 * t_zero + 0.5 * j_zero * t_zero * t_zero
    direction = _sign(0.0 - vel_zero_acc) or _sign(a0)
    if direction == 0:
        return 0.0
    jerk = direction * jerk_m_s3
    delta_v = -v0
    t1 = _time_rising(a0, delta_v, jerk, accel_max_m_s2)
    t3 = max(a0 / jerk + t1, 0.0)
    t2 = 0.0
    den = a0 + jerk * t1
    if abs(den) > _EPS:
        t2 = max((-0.5 * t1 * t1 * jerk - t1 * t3 * jerk - t1 * a0 + 0.5 * t3 * t3 * jerk - t3 * a0 + delta_v) / den,
                 0.0)
    a, v, x = _poly(jerk, a0, v0, 0.0, t1)
    a, v, x = _poly(0.0, a, v, x, t2)
    _, _, x = _poly(-jerk, a, v, x, t3)
    return x


def horizontal_braking_distance_m(speed_m_s: float, lim: BrakingLimits) -> float:
    """PX4 computeBrakingDistanceMultirotor: braking plus the distance flown until the next check."""
    speed = abs(speed_m_s)
    accel = max(lim.acc_hor_m_s2, lim.acc_hor_max_m_s2)
    return braking_distance_m(speed, accel, lim.acc_hor_m_s2, lim.jerk_m_s3) + lim.check_period_s * speed


def vertical_braking_distance_m(climb_rate_m_s: float, lim: BrakingLimits) -> float:
    """PX4 computeVerticalBrakingDistanceMultirotor: signed like the climb rate (up positive)."""
    rate = abs(climb_rate_m_s)
    accel = max(lim.acc_up_m_s2, lim.acc_down_m_s2)
    # climbing is stopped by accelerating down, descending by accelerating up
    decel = lim.acc_down_m_s2 if climb_rate_m_s > 0.0 else lim.acc_up_m_s2
    distance = braking_distance_m(rate, accel, decel, lim.jerk_m_s3) + lim.check_period_s * rate
    return math.copysign(distance, climb_rate_m_s) if climb_rate_m_s != 0.0 else 0.0


def min_horizontal_fence_distance_m(lim: BrakingLimits) -> float:
    """PX4 updateMinHorDistToFenceMultirotor: twice the braking distance from standstill."""
    accel = max(lim.acc_hor_m_s2, lim.acc_hor_max_m_s2)
    return 2.0 * braking_distance_m(0.0, accel, lim.acc_hor_m_s2, lim.jerk_m_s3)


def min_vertical_fence_distance_m(lim: BrakingLimits) -> float:
    """PX4 updateMinVertDistToFenceMultirotor: twice the vertical braking from standstill."""
    accel = max(lim.acc_up_m_s2, lim.acc_down_m_s2)
    return 2.0 * braking_distance_m(0.0, accel, lim.acc_down_m_s2, lim.jerk_m_s3)


def _time_rising(a0: float, v3: float, jerk: float, a_max: float) -> float:
    """VelocitySmoothing computeT1 (minimum total time), saturated at the acceleration limit."""
    delta = 2.0 * a0 * a0 + 4.0 * jerk * v3
    if delta < 0.0:
        return 0.0
    root = math.sqrt(delta)
    t_plus, t_minus = (-a0 + 0.5 * root) / jerk, (-a0 - 0.5 * root) / jerk
    t1 = 0.0
    if t_plus >= 0.0 and a0 / jerk + t_plus >= 0.0:
        t1 = t_plus
    elif t_minus >= 0.0 and a0 / jerk + t_minus >= 0.0:
        t1 = t_minus
    accel_end = a0 + jerk * t1
    if accel_end > a_max:
        t1 = (a_max - a0) / jerk
    elif accel_end < -a_max:
        t1 = (-a_max - a0) / jerk
    return max(t1, 0.0)


def _poly(jerk: float, a0: float, v0: float, x0: float, t: float) -> tuple[float, float, float]:
    return (a0 + jerk * t, v0 + a0 * t + 0.5 * jerk * t * t,
            x0 + v0 * t + 0.5 * a0 * t * t + jerk * t * t * t / 6.0)


def _sign(x: float) -> int:
    return int(x > 0.0) - int(x < 0.0)
