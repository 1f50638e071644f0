"""Figures of merit of a takeoff / hover / land flight, from a sampled trajectory.

Pure math on arrays: times (s) and NED positions (m) of the vehicle, plus the times of the
flight's steps. The trajectory can be the simulator's ground truth or the autopilot's own
LOCAL_POSITION_NED; the caller says which in `source`.

Definitions (all horizontal distances in the NED x-y plane, altitude = up from the takeoff point):
- takeoff time: from the takeoff command to the first sample within `reach_tolerance_m` of the
  target altitude;
- overshoot: highest altitude above the target between the takeoff command and the land command
  (0 if it never went above);
- hover RMS: over the hover window, horizontal RMS distance from the takeoff point and vertical
  RMS error from the target altitude;
- landing distance: horizontal distance of the last sample from the takeoff point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REACH_TOLERANCE_M = 0.3  # "within 0.3 m of 10 m" (project requirements, takeoff figure)


@dataclass(frozen=True)
class StepTimes:
    """Times of the flight's steps on the trajectory's clock, s."""

    takeoff_command_s: float
    hover_start_s: float
    hover_end_s: float
    land_command_s: float


@dataclass(frozen=True)
class FlightMetrics:
    source: str  # "ground truth" or "LOCAL_POSITION_NED"
    target_alt_m: float
    takeoff_time_s: float  # NaN if the target was never reached
    overshoot_m: float
    hover_rms_horizontal_m: float
    hover_rms_vertical_m: float
    landing_distance_m: float
    samples: int

    def lines(self) -> list[str]:
        """Human-readable summary lines, one figure each, with units."""
        reached = (f"{self.takeoff_time_s:.2f} s" if math.isfinite(self.takeoff_time_s)
                   else f"never within {REACH_TOLERANCE_M} m")
        return [
            f"measured from {self.source} ({self.samples} samples)",
            f"takeoff to within {REACH_TOLERANCE_M} m of {self.target_alt_m:g} m: {reached}",
            f"overshoot above {self.target_alt_m:g} m: {self.overshoot_m:.3f} m",
            f"hover RMS error, horizontal: {self.hover_rms_horizontal_m:.3f} m",
            f"hover RMS error, vertical: {self.hover_rms_vertical_m:.3f} m",
            f"landing distance from the takeoff point: {self.landing_distance_m:.3f} m",
        ]


class MetricsError(ValueError):
    """The trajectory does not cover the flight's steps."""


def _window(t_s: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    return (t_s >= start_s) & (t_s <= end_s)


def compute_flight_metrics(
    t_s: np.ndarray,
    pos_ned_m: np.ndarray,
    steps: StepTimes,
    target_alt_m: float,
    source: str,
    reach_tolerance_m: float = REACH_TOLERANCE_M,
) -> FlightMetrics:
    """The figures defined in the module docstring; MetricsError if a window has no sample."""
    t_s = np.asarray(t_s, dtype=float)
    pos_ned_m = np.asarray(pos_ned_m, dtype=float)
    if t_s.ndim != 1 or pos_ned_m.shape != (t_s.size, 3):
        raise MetricsError(f"need t (N,) and positions (N, 3), got {t_s.shape} and {pos_ned_m.shape}")
    order = np.argsort(t_s, kind="stable")
    t_s, pos_ned_m = t_s[order], pos_ned_m[order]

    before = np.nonzero(t_s <= steps.takeoff_command_s)[0]
    if before.size == 0:
        raise MetricsError(f"no sample at or before the takeoff command (t = {steps.takeoff_command_s:.3f} s)")
    origin_ned_m = pos_ned_m[before[-1]]
    alt_m = origin_ned_m[2] - pos_ned_m[:, 2]  # up from the takeoff point
    horizontal_m = np.hypot(pos_ned_m[:, 0] - origin_ned_m[0], pos_ned_m[:, 1] - origin_ned_m[1])

    flying = _window(t_s, steps.takeoff_command_s, steps.land_command_s)
    reached = np.nonzero(flying & (np.abs(alt_m - target_alt_m) <= reach_tolerance_m))[0]
    takeoff_time_s = t_s[reached[0]] - steps.takeoff_command_s if reached.size else math.nan
    overshoot_m = max(0.0, float(np.max(alt_m[flying])) - target_alt_m) if flying.any() else math.nan

    hover = _window(t_s, steps.hover_start_s, steps.hover_end_s)
    if not hover.any():
        raise MetricsError(f"no sample in the hover window {steps.hover_start_s:.3f}..{steps.hover_end_s:.3f} s")
    rms_h_m = float(np.sqrt(np.mean(horizontal_m[hover] ** 2)))
    rms_v_m = float(np.sqrt(np.mean((alt_m[hover] - target_alt_m) ** 2)))
    if t_s[-1] < steps.land_command_s:
        raise MetricsError(f"trajectory ends at {t_s[-1]:.3f} s, before the land command ({steps.land_command_s:.3f} s)")
    return FlightMetrics(
        source=source,
        target_alt_m=target_alt_m,
        takeoff_time_s=float(takeoff_time_s),
        overshoot_m=overshoot_m,
        hover_rms_horizontal_m=rms_h_m,
        hover_rms_vertical_m=rms_v_m,
        landing_distance_m=float(horizontal_m[-1]),
        samples=int(t_s.size),
    )


@dataclass(frozen=True)
class FlightBounds:
    """Limits a flight must meet (project requirements: takeoff, hover and landing figures)."""

    takeoff_time_s: float = 8.0  # within 0.3 m of the target within 8 s of the command
    overshoot_m: float = 0.5  # overshoot below 0.5 m
    hover_rms_horizontal_m: float = 0.3  # calm air; 1 m in a 5 m/s wind
    hover_rms_vertical_m: float = 0.2
    landing_distance_m: float = 0.5  # land within 0.5 m of the takeoff point


CALM_AIR_BOUNDS = FlightBounds()
WIND_HOVER_RMS_HORIZONTAL_M = 1.0  # hover horizontal RMS bound in a 5 m/s wind (project requirements)


def bound_failures(metrics: FlightMetrics, bounds: FlightBounds) -> list[str]:
    """One line per figure outside its bound (empty when the flight meets all of them)."""
    failures = []
    if not metrics.takeoff_time_s <= bounds.takeoff_time_s:  # NaN (never reached) fails too
        failures.append(f"takeoff time {metrics.takeoff_time_s:.2f} s > {bounds.takeoff_time_s:g} s")
    if not metrics.overshoot_m < bounds.overshoot_m:
        failures.append(f"overshoot {metrics.overshoot_m:.3f} m >= {bounds.overshoot_m:g} m")
    if not metrics.hover_rms_horizontal_m <= bounds.hover_rms_horizontal_m:
        failures.append(f"hover horizontal RMS {metrics.hover_rms_horizontal_m:.3f} m > {bounds.hover_rms_horizontal_m:g} m")
    if not metrics.hover_rms_vertical_m <= bounds.hover_rms_vertical_m:
        failures.append(f"hover vertical RMS {metrics.hover_rms_vertical_m:.3f} m > {bounds.hover_rms_vertical_m:g} m")
    if not metrics.landing_distance_m <= bounds.landing_distance_m:
        failures.append(f"landing distance {metrics.landing_distance_m:.3f} m > {bounds.landing_distance_m:g} m")
    return failures
