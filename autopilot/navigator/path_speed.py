"""How fast a jerk- and acceleration-limited path may go (pure math, SI units, NED m).

The constraints PX4 puts on its auto trajectories (src/lib/motion_planning/TrajectoryConstraints.hpp
computeXYSpeedFromWaypoints / computeStartXYSpeedFromWaypoints, src/lib/mathlib/math/TrajMath.hpp
computeMaxSpeedFromDistance / computeMaxSpeedInWaypoint):

- the speed from which the vehicle can still brake to a given speed over a distance, with a
  constant deceleration reached after a ramp of 2 acc / jerk;
- the speed at a waypoint that lets the vehicle turn toward the next one on a circle tangent to
  both legs at the acceptance radius, with a centripetal acceleration of MPC_XY_TRAJ_P x MPC_ACC_HOR;
- from these, going backwards over the waypoints, the horizontal speed allowed now.
"""
from __future__ import annotations

import math

SAME_POINT_M = 0.001           # waypoints closer than this are one point (PX4 TrajectoryConstraints 0.001)


def max_speed_from_distance(jerk_m_s3: float, acc_m_s2: float, distance_m: float, final_speed_m_s: float) -> float:
    """The highest speed from which braking at acc (after a ramp of 2 acc / jerk) reaches
    final_speed within distance: v^2 = v_final^2 + 2 acc (d - v 2 acc / jerk). Never below
    final_speed."""
    b = 4.0 * acc_m_s2 * acc_m_s2 / jerk_m_s3
    c = -2.0 * acc_m_s2 * max(0.0, distance_m) - final_speed_m_s * final_speed_m_s
    return max(0.5 * (-b + math.sqrt(b * b - 4.0 * c)), final_speed_m_s)


def max_speed_in_turn(angle_rad: float, acc_m_s2: float, radius_m: float) -> float:
    """Speed on the circle tangent to two legs that meet at angle_rad (pi: straight on, 0: back
    the same way), touching them radius_m from the corner, at centripetal acceleration acc."""
    return math.sqrt(acc_m_s2 * radius_m * math.tan(angle_rad / 2.0))


def leg_angle_rad(start, corner, after) -> float:
    """The angle at corner between the directions to start and to after (horizontal, radians)."""
    an, ae = start[0] - corner[0], start[1] - corner[1]
    bn, be = after[0] - corner[0], after[1] - corner[1]
    na, nb = math.hypot(an, ae), math.hypot(bn, be)
    if na < SAME_POINT_M or nb < SAME_POINT_M:
        return 0.0
    cos_angle = (an * bn + ae * be) / (na * nb)
    return math.acos(min(1.0, max(-1.0, cos_angle)))


def horizontal_distance_m(a, b) -> float:
    return math.hypot(b[0] - a[0], b[1] - a[1])


def speed_at_waypoint_m_s(start, target, after, exit_speed_m_s: float, cruise_m_s: float,
                          acc_turn_m_s2: float, acceptance_radius_m: float) -> float:
    """How fast to pass target flying start -> target -> after: zero when after is target (a stop)
    or within the acceptance radius of it, else the turn speed, never above exit_speed (what the
    next leg allows at its start) or the cruise speed."""
    leg_after_m = horizontal_distance_m(target, after)
    if leg_after_m <= SAME_POINT_M or leg_after_m < acceptance_radius_m:
        return 0.0
    angle = min(math.pi - 1e-6, leg_angle_rad(start, target, after))
    turn = max_speed_in_turn(angle, acc_turn_m_s2, acceptance_radius_m)
    return min(turn, exit_speed_m_s, cruise_m_s)


def horizontal_speed_m_s(position, target, after, cruise_m_s: float, jerk_m_s3: float, acc_m_s2: float,
                         acc_turn_m_s2: float, acceptance_radius_m: float) -> float:
    """The horizontal speed allowed at position flying to target then after (after = target: stop
    there): the speed that can still brake to the waypoint speed at target, which itself can
    still brake to a stop at after (PX4 computeXYSpeedFromWaypoints over three points)."""
    at_after = 0.0
    at_target_exit = min(cruise_m_s, max_speed_from_distance(jerk_m_s3, acc_m_s2,
                                                             horizontal_distance_m(target, after), at_after))
    at_target = speed_at_waypoint_m_s(position, target, after, at_target_exit, cruise_m_s, acc_turn_m_s2,
                                      acceptance_radius_m)
    now = max_speed_from_distance(jerk_m_s3, acc_m_s2, horizontal_distance_m(position, target), at_target)
    return min(cruise_m_s, now)


def vertical_speed_m_s(position, target, after, vel_max_m_s: float, jerk_m_s3: float, acc_m_s2: float,
                       alt_acceptance_m: float) -> float:
    """The vertical speed allowed at position flying to target then after: brake to a stop at the
    target's altitude unless the next leg goes on in altitude, then to the speed that turns
    within the altitude acceptance radius (PX4 PositionSmoothing::_getMaxZSpeed, in the plane of
    horizontal distance and altitude)."""
    arrival = 0.0
    if abs(after[2] - target[2]) > SAME_POINT_M:
        start_hz = (-horizontal_distance_m(position, target), position[2])
        after_hz = (horizontal_distance_m(target, after), after[2])
        angle = min(math.pi - 1e-6, leg_angle_rad(start_hz, (0.0, target[2]), after_hz))
        arrival = min(vel_max_m_s, max_speed_in_turn(angle, acc_m_s2, alt_acceptance_m))
    distance = abs(target[2] - position[2])
    return min(vel_max_m_s, max_speed_from_distance(jerk_m_s3, acc_m_s2, distance, arrival))
