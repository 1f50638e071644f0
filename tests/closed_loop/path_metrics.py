"""Figures of a flown path against its planned polyline: horizontal, NED m, numpy arrays.

- cross-track error: a sample's distance to the nearest segment of the planned polyline;
  samples inside the acceptance circle of an intermediate waypoint (a corner, where cutting is
  allowed) are left out;
- overshoot at a corner: the distance of a sample from the region the vehicle may be in while it
  turns, which is the union of the corner's acceptance disk and the inner side of the outgoing
  leg (the half-plane bounded by the outgoing leg's line that holds the incoming leg); the
  largest over the turn, from the moment the corner is reported reached until the vehicle heads
  along the outgoing leg (outside the disk, its velocity within acos(0.98) = 11.5 deg of the leg,
  PX4 PositionSmoothing's "turning" threshold) or the next waypoint is reached. A vehicle that
  carries on past the corner is measured from the disk's far edge; one that swings wide onto the
  next leg, from that leg's line;
- overshoot at the final waypoint: how far past it, along the last leg, the vehicle goes;
- expected time: path length / speed plus what each jerk-limited speed change costs against
  cruising (the start from rest, slowing to the turn speed at each corner and back, the stop).
"""
from __future__ import annotations

import math

import numpy as np

HEADING_ALONG_COS = 0.98      # PX4 PositionSmoothing::_isTurning threshold (11.5 deg)


def segment_distance_m(points_ne: np.ndarray, a, b) -> np.ndarray:
    """Distance of each point (n, 2) from the segment a -> b."""
    a, b = np.asarray(a, float)[:2], np.asarray(b, float)[:2]
    d = b - a
    s = np.clip(((points_ne - a) @ d) / max(float(d @ d), 1e-12), 0.0, 1.0)
    return np.hypot(*(points_ne - (a + s[:, None] * d)).T)


def cross_track_m(points_ne: np.ndarray, polyline, radius_m: float) -> np.ndarray:
    """Distance of each point from the polyline, for the points outside the acceptance circles of
    its intermediate waypoints (polyline[1:-1])."""
    dist = np.min([segment_distance_m(points_ne, polyline[k], polyline[k + 1]) for k in range(len(polyline) - 1)],
                  axis=0)
    outside = np.ones(len(points_ne), dtype=bool)
    for corner in polyline[1:-1]:
        outside &= np.hypot(*(points_ne - np.asarray(corner, float)[:2]).T) > radius_m
    return dist[outside]


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)[:2]
    return v / np.linalg.norm(v)


def turn_end_index(points_ne: np.ndarray, vel_ne: np.ndarray, corner, after, radius_m: float) -> int:
    """The first sample outside the corner's disk heading along corner -> after; len if none."""
    u_out = _unit(np.asarray(after, float)[:2] - np.asarray(corner, float)[:2])
    speed = np.hypot(*vel_ne.T)
    outside = np.hypot(*(points_ne - np.asarray(corner, float)[:2]).T) > radius_m
    along = (vel_ne @ u_out) >= HEADING_ALONG_COS * np.maximum(speed, 1e-9)
    hits = np.flatnonzero(outside & along & (speed > 0.0))
    return int(hits[0]) if hits.size else len(points_ne)


def corner_overshoot_m(points_ne: np.ndarray, before, corner, after, radius_m: float) -> float:
    """Largest distance of the points from the union of the corner's acceptance disk and the inner
    side of the outgoing leg (see the module docstring); 0 when none is outside it."""
    c = np.asarray(corner, float)[:2]
    u_out = _unit(np.asarray(after, float)[:2] - c)
    normal = np.array([-u_out[1], u_out[0]])
    inner_side = np.sign((np.asarray(before, float)[:2] - c) @ normal)   # the incoming leg's side
    outward = -(points_ne - c) @ normal * inner_side                    # > 0 outside the outgoing line
    to_disk = np.hypot(*(points_ne - c).T) - radius_m
    return float(max(0.0, np.max(np.minimum(to_disk, outward), initial=0.0)))


def stop_overshoot_m(points_ne: np.ndarray, before, last) -> float:
    """How far past the last waypoint, along the leg before -> last, the points go (0 if never)."""
    u_in = _unit(np.asarray(last, float)[:2] - np.asarray(before, float)[:2])
    return float(max(0.0, np.max((points_ne - np.asarray(last, float)[:2]) @ u_in, initial=0.0)))


def speed_change_s(delta_v_m_s: float, acc_m_s2: float, jerk_m_s3: float) -> float:
    """Duration of a jerk-limited speed change (jerk ramps to acc, holds it, ramps back)."""
    dv = abs(delta_v_m_s)
    if dv >= acc_m_s2 * acc_m_s2 / jerk_m_s3:
        return dv / acc_m_s2 + acc_m_s2 / jerk_m_s3
    return 2.0 * math.sqrt(dv / jerk_m_s3)


def time_lost_s(other_m_s: float, cruise_m_s: float, acc_m_s2: float, jerk_m_s3: float) -> float:
    """What changing between cruise and other costs against covering the same distance at cruise
    (the profile is symmetric: its mean speed is the mean of the two)."""
    dv = abs(cruise_m_s - other_m_s)
    return speed_change_s(dv, acc_m_s2, jerk_m_s3) * dv / (2.0 * cruise_m_s)


def expected_time_s(polyline, cruise_m_s: float, corner_speeds_m_s, acc_m_s2: float, jerk_m_s3: float) -> float:
    """Length / cruise speed plus the time lost starting from rest, slowing to each corner's speed
    and back, and stopping at the end (each leg long enough to reach the cruise speed)."""
    length = sum(math.hypot(polyline[k + 1][0] - polyline[k][0], polyline[k + 1][1] - polyline[k][1])
                 for k in range(len(polyline) - 1))
    lost = 2.0 * time_lost_s(0.0, cruise_m_s, acc_m_s2, jerk_m_s3)
    lost += sum(2.0 * time_lost_s(v, cruise_m_s, acc_m_s2, jerk_m_s3) for v in corner_speeds_m_s)
    return length / cruise_m_s + lost
