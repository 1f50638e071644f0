"""How well a flown track follows a planned path of waypoints (pure numpy, horizontal NE, m).

The figures of `sitl demo --mission` (fleet/demo_mission.py) and of the closed-loop square
(tests/closed_loop/test_path_square_closed_loop.py). The planned polyline is start -> W1 -> ... ->
Wn in the track's frame; a waypoint is "reported reached" when the vehicle says so
(MISSION_ITEM_REACHED, MissionProgress.reached_count), or, without such reports, at the first
sample inside its acceptance circle.

- cross-track error: a sample's distance to the nearest segment of the planned polyline, from
  the start of the first leg until the last waypoint is reported reached; samples inside the
  acceptance circle of an intermediate waypoint (a corner, where cutting is allowed) are left out;
- overshoot at a corner: the distance of a sample from the region the vehicle may be in while it
  turns, which is the union of the corner's acceptance disk and the inner side of the outgoing
  leg (the half-plane bounded by the outgoing leg's line that holds the incoming leg); the
  largest over the turn, from the moment the corner is reported reached until the vehicle heads
  along the outgoing leg (outside the disk, its velocity within acos(0.98) = 11.5 deg of the leg,
  PX4 PositionSmoothing's "turning" threshold) or the next waypoint is reached. A vehicle that
  carries on past the corner is measured from the disk's far edge; one that swings wide onto the
  next leg, from that leg's line;
- overshoot at the final waypoint: how far past it, along the last leg, the vehicle goes (from
  the moment the waypoint before it is reported reached to the end of the track);
- flown time: from the start of the first leg (the track's first sample) until the last waypoint
  is reported reached;
- expected time: each leg at the cruise speed plus what each jerk-limited speed change costs
  against cruising (the start from rest, slowing to the turn speed at each corner and back, the
  stop); a leg too short to reach the cruise speed is flown at the highest speed it allows. The
  turn speed at a corner is the smoother's (autopilot/navigator/path_speed.py max_speed_in_turn:
  the circle tangent to both legs at the acceptance radius, centripetal acceleration
  MPC_XY_TRAJ_P x MPC_ACC_HOR), never above the cruise speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.navigator.path_speed import leg_angle_rad, max_speed_in_turn

HEADING_ALONG_COS = 0.98      # PX4 PositionSmoothing::_isTurning threshold (11.5 deg)
STRAIGHT_ON_RAD = math.pi - 1e-6    # a corner's angle is kept below pi (no turn: tan(pi / 2) is infinite)
PEAK_SPEED_ITERATIONS = 60    # bisection steps for a short leg's peak speed (1e-18 of the cruise speed)


class PathMetricsError(ValueError):
    """The track never reached the waypoints, or the inputs are not a path."""


# ---------------------------------------------------------------------- the figures' definitions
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


# ---------------------------------------------------------------------- the expected time
def speed_change_s(delta_v_m_s: float, acc_m_s2: float, jerk_m_s3: float) -> float:
    """Duration of a jerk-limited speed change (jerk ramps to acc, holds it, ramps back)."""
    dv = abs(delta_v_m_s)
    if dv >= acc_m_s2 * acc_m_s2 / jerk_m_s3:
        return dv / acc_m_s2 + acc_m_s2 / jerk_m_s3
    return 2.0 * math.sqrt(dv / jerk_m_s3)


def speed_change_m(from_m_s: float, to_m_s: float, acc_m_s2: float, jerk_m_s3: float) -> float:
    """Distance covered changing speed from one to the other (the profile is symmetric: its mean
    speed is the mean of the two)."""
    return speed_change_s(to_m_s - from_m_s, acc_m_s2, jerk_m_s3) * 0.5 * (from_m_s + to_m_s)


def time_lost_s(other_m_s: float, cruise_m_s: float, acc_m_s2: float, jerk_m_s3: float) -> float:
    """What changing between cruise and other costs against covering the same distance at cruise
    (the profile is symmetric: its mean speed is the mean of the two)."""
    dv = abs(cruise_m_s - other_m_s)
    return speed_change_s(dv, acc_m_s2, jerk_m_s3) * dv / (2.0 * cruise_m_s)


def leg_time_s(length_m: float, entry_m_s: float, exit_m_s: float, cruise_m_s: float, acc_m_s2: float,
               jerk_m_s3: float) -> float:
    """A leg entered at entry_m_s and left at exit_m_s: up to the cruise speed, cruising, down to
    the exit speed; a leg too short for that peaks at the speed whose two changes fill it (the
    entry and exit speeds themselves assumed reachable within the leg)."""
    def changes_m(peak_m_s: float) -> float:
        return (speed_change_m(entry_m_s, peak_m_s, acc_m_s2, jerk_m_s3)
                + speed_change_m(peak_m_s, exit_m_s, acc_m_s2, jerk_m_s3))

    def changes_s(peak_m_s: float) -> float:
        return (speed_change_s(peak_m_s - entry_m_s, acc_m_s2, jerk_m_s3)
                + speed_change_s(peak_m_s - exit_m_s, acc_m_s2, jerk_m_s3))

    if changes_m(cruise_m_s) <= length_m:
        return length_m / cruise_m_s + time_lost_s(entry_m_s, cruise_m_s, acc_m_s2, jerk_m_s3) \
            + time_lost_s(exit_m_s, cruise_m_s, acc_m_s2, jerk_m_s3)
    low, high = max(entry_m_s, exit_m_s), cruise_m_s
    for _ in range(PEAK_SPEED_ITERATIONS):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if changes_m(mid) <= length_m else (low, mid)
    return changes_s(low)


def leg_lengths_m(polyline) -> list[float]:
    """Horizontal length of each leg polyline[k] -> polyline[k + 1]."""
    return [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(polyline[:-1], polyline[1:])]


def expected_time_s(polyline, cruise_m_s: float, corner_speeds_m_s, acc_m_s2: float, jerk_m_s3: float) -> float:
    """Length / cruise speed plus the time lost starting from rest, slowing to each corner's speed
    (polyline[1:-1]) and back, and stopping at the end; a short leg at the highest speed it allows."""
    speeds = [0.0] + [min(cruise_m_s, float(v)) for v in corner_speeds_m_s] + [0.0]
    if len(speeds) != len(polyline):
        raise PathMetricsError(f"{len(polyline) - 2} corners need as many corner speeds, got {len(speeds) - 2}")
    return sum(leg_time_s(length_m, speeds[k], speeds[k + 1], cruise_m_s, acc_m_s2, jerk_m_s3)
               for k, length_m in enumerate(leg_lengths_m(polyline)))


def corner_speeds_m_s(polyline, cruise_m_s: float, turn_acc_m_s2: float, radius_m: float) -> tuple[float, ...]:
    """The smoother's speed at each corner (polyline[1:-1]): the turn on the circle tangent to both
    legs at the acceptance radius (path_speed.max_speed_in_turn), at most the cruise speed."""
    return tuple(min(cruise_m_s, max_speed_in_turn(min(STRAIGHT_ON_RAD, leg_angle_rad(a, c, b)), turn_acc_m_s2,
                                                   radius_m))
                 for a, c, b in zip(polyline[:-2], polyline[1:-1], polyline[2:]))


# ---------------------------------------------------------------------- one track's figures
@dataclass(frozen=True)
class SpeedProfile:
    """What the path is planned with: the speed and PX4's limits of its auto trajectories."""
    cruise_m_s: float        # the mission's horizontal speed (DO_CHANGE_SPEED, else MPC_XY_CRUISE)
    acc_m_s2: float          # MPC_ACC_HOR
    jerk_m_s3: float         # MPC_JERK_AUTO
    turn_acc_m_s2: float     # MPC_XY_TRAJ_P x MPC_ACC_HOR: the centripetal acceleration of a turn

    @classmethod
    def from_config(cls, cfg, cruise_m_s: float) -> "SpeedProfile":
        """From a CommanderConfig (autopilot/commander/params.py)."""
        return cls(cruise_m_s, cfg.mpc_acc_hor, cfg.mpc_jerk_auto, cfg.mpc_xy_traj_p * cfg.mpc_acc_hor)


@dataclass(frozen=True)
class PathMetrics:
    cross_track_rms_m: float
    cross_track_max_m: float
    corner_overshoot_m: tuple[float, ...]   # per corner (the waypoints before the last)
    stop_overshoot_m: float                 # past the last waypoint
    reached_s: tuple[float, ...]            # when each waypoint was reported reached
    path_length_m: float                    # start -> last waypoint along the legs
    flown_s: float                          # start of the first leg -> last waypoint reported reached
    expected_s: float                       # expected_time_s of the path
    samples: int                            # cross-track samples used

    @property
    def overshoot_max_m(self) -> float:
        return max(self.corner_overshoot_m + (self.stop_overshoot_m,))

    @property
    def time_ratio(self) -> float:
        """flown / expected time."""
        return self.flown_s / self.expected_s if self.expected_s > 0 else float("nan")

    def summary_lines(self) -> list[str]:
        corners = ", ".join(f"{o:.2f}" for o in self.corner_overshoot_m) or "none"
        return [f"cross-track error RMS {self.cross_track_rms_m:.3f} m, max {self.cross_track_max_m:.3f} m "
                f"({self.samples} samples)",
                f"overshoot at the corners {corners} m, past the last waypoint {self.stop_overshoot_m:.2f} m",
                f"{self.path_length_m:.1f} m path in {self.flown_s:.2f} s (jerk-limited profile "
                f"{self.expected_s:.2f} s, {100.0 * (self.time_ratio - 1.0):+.1f} %)"]


def path_metrics(t_s, pos_ned_m, polyline_ne_m, acceptance_radius_m: float, profile: SpeedProfile,
                 reached_s=None, vel_ned_m_s=None) -> PathMetrics:
    """Figures of the track (t_s (N,) s from the start of the first leg on, pos_ned_m (N, 3) m,
    vel_ned_m_s (N, 3) m/s or None: from the positions) against polyline_ne_m (start, W1 .. Wn; NE m),
    reached_s the time each of W1 .. Wn was reported reached (None: the track's first sample in
    its acceptance circle). Definitions: the module docstring."""
    t_s, ne, polyline = _checked_inputs(t_s, pos_ned_m, polyline_ne_m, acceptance_radius_m, profile)
    vel_ne = (np.gradient(ne, t_s, axis=0) if vel_ned_m_s is None
              else np.asarray(vel_ned_m_s, dtype=float).reshape(-1, 3)[:, :2])
    reached = _reached_indices(t_s, ne, polyline, acceptance_radius_m, reached_s)
    square = slice(0, reached[-1] + 1)
    xtrack = cross_track_m(ne[square], polyline, acceptance_radius_m)
    if not len(xtrack):
        xtrack = np.zeros(1)
    corners = tuple(_turn_overshoot_m(ne, vel_ne, polyline, k, reached, acceptance_radius_m)
                    for k in range(1, len(polyline) - 1))
    stop_from = reached[-2] if len(reached) > 1 else 0
    corner_speeds = corner_speeds_m_s(polyline, profile.cruise_m_s, profile.turn_acc_m_s2, acceptance_radius_m)
    return PathMetrics(
        cross_track_rms_m=float(np.sqrt(np.mean(xtrack ** 2))), cross_track_max_m=float(np.max(xtrack)),
        corner_overshoot_m=corners, stop_overshoot_m=stop_overshoot_m(ne[stop_from:], polyline[-2], polyline[-1]),
        reached_s=tuple(float(t_s[i]) for i in reached), path_length_m=float(sum(leg_lengths_m(polyline))),
        flown_s=float(t_s[reached[-1]] - t_s[0]),
        expected_s=expected_time_s(polyline, profile.cruise_m_s, corner_speeds, profile.acc_m_s2, profile.jerk_m_s3),
        samples=int(len(xtrack)))


def _checked_inputs(t_s, pos_ned_m, polyline_ne_m, radius_m: float, profile: SpeedProfile):
    t_s = np.asarray(t_s, dtype=float)
    ne = np.asarray(pos_ned_m, dtype=float).reshape(-1, 3)[:, :2]
    polyline = [np.asarray(p, dtype=float).reshape(-1)[:2] for p in polyline_ne_m]
    limits = (radius_m, profile.cruise_m_s, profile.acc_m_s2, profile.jerk_m_s3, profile.turn_acc_m_s2)
    if len(polyline) < 2 or len(ne) != len(t_s) or len(t_s) < 2 or not all(x > 0.0 for x in limits):
        raise PathMetricsError(f"need a start and waypoints (got {len(polyline)} points), matching times and "
                               f"positions (got {len(t_s)} and {len(ne)}), a positive acceptance radius, speed, "
                               f"acceleration, jerk and turn acceleration (got {limits})")
    return t_s, ne, polyline


def _reached_indices(t_s, ne, polyline, radius_m: float, reached_s) -> list[int]:
    """Sample index at which each waypoint polyline[1:] was reported reached."""
    if reached_s is not None:
        if len(reached_s) != len(polyline) - 1:
            raise PathMetricsError(f"{len(polyline) - 1} waypoints, but {len(reached_s)} reported reached")
        return [min(int(np.searchsorted(t_s, r)), len(t_s) - 1) for r in reached_s]
    reached, i = [], 0
    for k, wp in enumerate(polyline[1:]):
        inside = np.flatnonzero(np.hypot(*(ne[i:] - wp).T) <= radius_m)
        if not inside.size:
            raise PathMetricsError(f"waypoint {k + 1} at {wp.round(2).tolist()} m never reached "
                                   f"within {radius_m:g} m")
        i += int(inside[0])
        reached.append(i)
    return reached


def _turn_overshoot_m(ne, vel_ne, polyline, k: int, reached: list[int], radius_m: float) -> float:
    """corner_overshoot_m at polyline[k] (reached at reached[k - 1]) over its turn."""
    start, stop = reached[k - 1], reached[k]
    end = start + turn_end_index(ne[start:stop], vel_ne[start:stop], polyline[k], polyline[k + 1], radius_m)
    return corner_overshoot_m(ne[start:end + 1], polyline[k - 1], polyline[k], polyline[k + 1], radius_m)


# ---------------------------------------------------------------------- the bounds
@dataclass(frozen=True)
class PathBounds:
    """Mission flight-quality bounds (issue 9's figures for a 20 m square at 5 m/s)."""
    cross_track_rms_m: float = 0.3
    cross_track_max_m: float = 1.0
    overshoot_m: float = 0.5
    time_tolerance: float = 0.25      # |flown / expected time - 1|


MISSION_BOUNDS = PathBounds()


def path_bound_failures(metrics: PathMetrics, bounds: PathBounds = MISSION_BOUNDS) -> list[str]:
    """One line per figure outside its bound (NaN fails)."""
    failures = []
    if not metrics.cross_track_rms_m <= bounds.cross_track_rms_m:
        failures.append(f"cross-track RMS {metrics.cross_track_rms_m:.2f} m > {bounds.cross_track_rms_m:g} m")
    if not metrics.cross_track_max_m <= bounds.cross_track_max_m:
        failures.append(f"cross-track max {metrics.cross_track_max_m:.2f} m > {bounds.cross_track_max_m:g} m")
    if not metrics.overshoot_max_m <= bounds.overshoot_m:
        failures.append(f"overshoot {metrics.overshoot_max_m:.2f} m > {bounds.overshoot_m:g} m")
    if not abs(metrics.time_ratio - 1.0) <= bounds.time_tolerance:
        failures.append(f"time {metrics.flown_s:.1f} s is {metrics.time_ratio:.2f} x the expected "
                        f"{metrics.expected_s:.1f} s (allowed: within {100.0 * bounds.time_tolerance:g} %)")
    return failures
