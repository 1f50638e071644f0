"""How well a flown track follows a planned path of waypoints (pure numpy, horizontal NE, m).

Definitions (the mission figures of `sitl demo --mission` and the flight-quality tests):
- legs: the straight segments start -> W1 -> W2 -> ... -> Wn;
- cross-track error: a sample's horizontal distance to the nearest leg, over the samples from
  the start of the first leg to the arrival at the last waypoint, leaving out the samples inside
  a waypoint's acceptance circle (where a smooth path is allowed to cut the corner);
- overshoot at a waypoint: how far outside its acceptance circle the vehicle gets while it is
  still past the waypoint along the leg it came in on (for a corner: it ran wide before it turned;
  for the last waypoint: it ran past the point it was to stop at), from its arrival at the circle
  to its arrival at the next one;
- expected time: path length / speed plus speed / acceleration (the time a trapezoidal speed
  profile loses to speeding up and slowing down).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class PathMetricsError(ValueError):
    """The track never reached the waypoints, or the inputs are not a path."""


@dataclass(frozen=True)
class PathMetrics:
    cross_track_rms_m: float
    cross_track_max_m: float
    overshoot_m: tuple[float, ...]        # per waypoint
    arrival_s: tuple[float, ...]          # sample time of each arrival at a waypoint's circle
    path_length_m: float                  # start -> last waypoint along the legs
    flown_s: float                        # from the last sample within 1 m of the start to the last arrival
    expected_s: float                     # expected_time_s of the path at the given speed and acceleration
    samples: int                          # cross-track samples used

    @property
    def overshoot_max_m(self) -> float:
        return max(self.overshoot_m) if self.overshoot_m else 0.0

    @property
    def time_ratio(self) -> float:
        """flown / expected time."""
        return self.flown_s / self.expected_s if self.expected_s > 0 else float("nan")

    def summary_lines(self) -> list[str]:
        return [f"cross-track error RMS {self.cross_track_rms_m:.2f} m, max {self.cross_track_max_m:.2f} m "
                f"({self.samples} samples)",
                "overshoot past the acceptance circles: " + ", ".join(f"{o:.2f}" for o in self.overshoot_m) + " m",
                f"{self.path_length_m:.1f} m path in {self.flown_s:.1f} s (straight-line profile "
                f"{self.expected_s:.1f} s, ratio {self.time_ratio:.2f})"]


def expected_time_s(length_m: float, speed_m_s: float, acc_m_s2: float) -> float:
    """Time along length_m at speed_m_s starting and ending at rest with acceleration acc_m_s2."""
    if length_m <= speed_m_s ** 2 / acc_m_s2:      # never reaches the cruise speed
        return 2.0 * float(np.sqrt(length_m / acc_m_s2))
    return length_m / speed_m_s + speed_m_s / acc_m_s2


def _distance_to_segments(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) horizontal distance of each point to the nearest of the segments a[k] -> b[k]."""
    d = b - a                                           # (K, 2)
    length2 = np.maximum((d ** 2).sum(axis=1), 1e-12)   # (K,)
    rel = points[:, None, :] - a[None, :, :]            # (N, K, 2)
    t = np.clip((rel * d[None]).sum(axis=2) / length2[None], 0.0, 1.0)
    nearest = a[None] + t[..., None] * d[None]
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(axis=2)).min(axis=1)


def path_metrics(t_s, pos_ned_m, start_ne_m, waypoints_ne_m, acceptance_radius_m: float, speed_m_s: float,
                 acc_m_s2: float) -> PathMetrics:
    """Figures of the track (t_s (N,) s, pos_ned_m (N, 3) m) against start -> waypoints (NE, m)
    flown at speed_m_s with accelerations of acc_m_s2."""
    t_s = np.asarray(t_s, dtype=float)
    ne = np.asarray(pos_ned_m, dtype=float)[:, :2]
    wps = np.asarray(waypoints_ne_m, dtype=float).reshape(-1, 2)
    start = np.asarray(start_ne_m, dtype=float).reshape(2)
    if len(wps) == 0 or len(ne) != len(t_s) or acceptance_radius_m <= 0.0 or speed_m_s <= 0.0 or acc_m_s2 <= 0.0:
        raise PathMetricsError("need waypoints, matching times and positions, a positive acceptance radius, "
                               "speed and acceleration")
    corners = np.vstack([start, wps])
    arrivals = _arrivals(ne, wps, acceptance_radius_m)
    first, last = _first_leg_start(ne, start, arrivals), arrivals[-1]
    window = ne[first:last + 1]
    outside = np.min(np.linalg.norm(window[:, None, :] - wps[None], axis=2), axis=1) > acceptance_radius_m
    used = window[outside]
    errors = _distance_to_segments(used, corners[:-1], corners[1:]) if len(used) else np.zeros(1)
    overshoot = tuple(_overshoot(ne, corners, k, arrivals, acceptance_radius_m) for k in range(len(wps)))
    length_m = float(np.linalg.norm(np.diff(corners, axis=0), axis=1).sum())
    return PathMetrics(float(np.sqrt(np.mean(errors ** 2))), float(errors.max()), overshoot,
                       tuple(float(t_s[i]) for i in arrivals), length_m, float(t_s[last] - t_s[first]),
                       expected_time_s(length_m, speed_m_s, acc_m_s2), int(len(used)))


def _arrivals(ne: np.ndarray, wps: np.ndarray, radius_m: float) -> list[int]:
    """Sample index of the first arrival in each waypoint's circle, in order."""
    arrivals, i = [], 0
    for k, wp in enumerate(wps):
        inside = np.nonzero(np.linalg.norm(ne[i:] - wp, axis=1) <= radius_m)[0]
        if not len(inside):
            raise PathMetricsError(f"waypoint {k + 1} at {wp.round(2).tolist()} m never reached "
                                   f"within {radius_m:g} m")
        i += int(inside[0])
        arrivals.append(i)
    return arrivals


def _first_leg_start(ne: np.ndarray, start: np.ndarray, arrivals: list[int]) -> int:
    """The last sample before the first arrival that is at the start point (within 1 m), else 0."""
    near = np.nonzero(np.linalg.norm(ne[:arrivals[0]] - start, axis=1) <= 1.0)[0]
    return int(near[-1]) if len(near) else 0


def _overshoot(ne: np.ndarray, corners: np.ndarray, k: int, arrivals: list[int], radius_m: float) -> float:
    wp, came_from = corners[k + 1], corners[k]
    incoming = wp - came_from
    norm = np.linalg.norm(incoming)
    if norm < 1e-9:
        return 0.0
    u = incoming / norm
    end = arrivals[k + 1] if k + 1 < len(arrivals) else len(ne)
    rel = ne[arrivals[k]:end] - wp
    past = rel @ u > 0.0
    if k + 2 < len(corners):             # a corner: only until the vehicle is on its way along the next leg
        outgoing = corners[k + 2] - wp
        if np.linalg.norm(outgoing) > 1e-9:
            past &= rel @ (outgoing / np.linalg.norm(outgoing)) <= radius_m
    if not past.any():
        return 0.0
    return float(max(0.0, np.linalg.norm(rel[past], axis=1).max() - radius_m))


@dataclass(frozen=True)
class PathBounds:
    """Mission flight-quality bounds (issue 9's figures for a 20 m square at 5 m/s)."""
    cross_track_rms_m: float = 0.3
    cross_track_max_m: float = 1.0
    overshoot_m: float = 0.5
    time_ratio: float = 1.25          # flown / expected time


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
    if not metrics.time_ratio <= bounds.time_ratio:
        failures.append(f"time {metrics.flown_s:.1f} s is {metrics.time_ratio:.2f} x the expected {metrics.expected_s:.1f} s")
    return failures
