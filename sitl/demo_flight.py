"""The demo flight on a running stack, measured: arm, take off, hover, land, auto-disarm.

The flight itself is gcs_scripts.takeoff_hover_land.fly over the stack's MAVLink GCS port. While
it flies, the simulator's ground truth (Zenoh `sitl/{i}/truth`) and the autopilot's
LOCAL_POSITION_NED are recorded; the figures are computed from ground truth when it arrived,
else from LOCAL_POSITION_NED. Used by `sitl demo`, the flight-quality tests and the benchmark.

Clocks: the step times are vehicle time (the autopilot's time_boot_ms, its interface time), which
runs ahead of the simulation time by the wall duration of HIL outages (the wait for the simulator
at start among them). The offset is measured by overlaying LOCAL_POSITION_NED (vehicle time) on
the autopilot's Zenoh estimate (`autopilot/{i}/estimate`, simulation time): the same estimated
positions under two clocks (sitl.clock_alignment). Ground truth is then read at step - offset.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

from gcs_scripts.common import MAV, ScriptError, Vehicle, connect
from gcs_scripts.takeoff_hover_land import FlightTimeline, fly
from sitl.clock_alignment import AlignmentError, clock_offset_s
from sitl.flight_metrics import FlightMetrics, MetricsError, StepTimes, compute_flight_metrics
from sitl.stack import Stack
from sitl.truth_recorder import EstimateRecorder, PositionRecorder, TruthRecorder

TRUTH_TAIL_WAIT_S = 3.0  # wall seconds to wait for the truth samples up to the disarm to arrive
MIN_TRUTH_SAMPLES = 100  # fewer than this (2 s at 50 Hz) and ground truth is not used
LOCAL_POSITION_RATE_HZ = 50.0  # asked of the autopilot (its GCS default is 1 Hz, as PX4's)
MAX_CLOCK_OFFSET_S = 300.0  # largest vehicle-minus-simulation clock offset searched for
MAX_ALIGNMENT_RMS_M = 0.05  # LOCAL_POSITION_NED and the Zenoh estimate are the same numbers


class LocalPositionRecorder:
    """Keeps (time_boot_ms, x, y, z) from one vehicle's LOCAL_POSITION_NED."""

    def __init__(self):
        self._lock = threading.Lock()
        self._rows: list[tuple[float, float, float, float]] = []

    def __call__(self, msg) -> None:
        if msg.get_type() == "LOCAL_POSITION_NED":
            with self._lock:
                self._rows.append((msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.z))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        with self._lock:
            rows = np.asarray(self._rows, dtype=float).reshape(-1, 4)
        return rows[:, 0], rows[:, 1:]


@dataclass(frozen=True)
class DemoResult:
    alt_m: float
    hover_s: float
    timeline: FlightTimeline
    metrics: FlightMetrics  # from ground truth when available
    local_metrics: FlightMetrics | None  # from LOCAL_POSITION_NED, for comparison
    disarmed: bool
    flight_vehicle_s: float  # connection to disarm, vehicle time
    flight_wall_s: float  # the same span, wall time
    clock_offset_s: float | None  # vehicle time - simulation time; None when not measured

    @property
    def real_time_factor(self) -> float:
        return self.flight_vehicle_s / self.flight_wall_s if self.flight_wall_s > 0 else float("nan")

    def summary_lines(self) -> list[str]:
        lines = list(self.metrics.lines())
        if self.local_metrics is not None and self.metrics.source != self.local_metrics.source:
            lm = self.local_metrics
            lines.append(
                f"autopilot's own estimate (LOCAL_POSITION_NED): hover RMS horizontal {lm.hover_rms_horizontal_m:.3f} m, "
                f"vertical {lm.hover_rms_vertical_m:.3f} m, landing distance {lm.landing_distance_m:.3f} m"
            )
        if self.clock_offset_s is not None:
            lines.append(f"vehicle clock ahead of the simulation by {self.clock_offset_s:.3f} s (HIL waits)")
        lines.append(f"disarmed after landing: {'yes' if self.disarmed else 'no'}")
        lines.append(
            f"real-time factor: {self.real_time_factor:.1f}x ({self.flight_vehicle_s:.1f} s of flight in "
            f"{self.flight_wall_s:.1f} s wall)"
        )
        return lines


def step_times(timeline: FlightTimeline, offset_s: float = 0.0) -> StepTimes:
    """The flight's step times on a clock that is `offset_s` behind the vehicle's."""
    return StepTimes(
        takeoff_command_s=timeline.takeoff_command_ms / 1000.0 - offset_s,
        hover_start_s=timeline.hover_start_ms / 1000.0 - offset_s,
        hover_end_s=timeline.hover_end_ms / 1000.0 - offset_s,
        land_command_s=timeline.land_command_ms / 1000.0 - offset_s,
    )


def _wait_recorded_until(recorder: PositionRecorder, t_us: int) -> None:
    deadline = time.monotonic() + TRUTH_TAIL_WAIT_S
    while time.monotonic() < deadline:
        latest = recorder.latest()
        if latest is not None and latest[0] >= t_us:
            return
        time.sleep(0.02)


def vehicle_clock_offset_s(timeline: FlightTimeline, local: LocalPositionRecorder,
                           estimate: EstimateRecorder) -> float:
    """Vehicle time - simulation time, from LOCAL_POSITION_NED against the Zenoh estimate."""
    local_t, local_pos = local.arrays()
    flight = (local_t >= timeline.takeoff_command_ms / 1000.0) & (local_t <= timeline.disarmed_ms / 1000.0)
    est_t, est_pos, _ = estimate.arrays()
    offset_s, rms_m = clock_offset_s(local_t[flight], local_pos[flight], est_t, est_pos, MAX_CLOCK_OFFSET_S)
    if rms_m > MAX_ALIGNMENT_RMS_M:
        raise AlignmentError(f"LOCAL_POSITION_NED and the Zenoh estimate differ by {rms_m:.3f} m RMS at the best "
                             f"clock offset ({offset_s:.3f} s)")
    return offset_s


def measure(timeline: FlightTimeline, alt_m: float, truth: TruthRecorder | None, estimate: EstimateRecorder | None,
            local: LocalPositionRecorder) -> tuple[FlightMetrics, FlightMetrics | None, float | None]:
    """(preferred metrics, LOCAL_POSITION_NED metrics or None, vehicle clock offset s or None).

    ScriptError if the flight can be measured neither from ground truth nor from LOCAL_POSITION_NED.
    """
    local_metrics = None
    local_error = "no LOCAL_POSITION_NED"
    t_s, pos = local.arrays()
    if t_s.size:
        try:
            local_metrics = compute_flight_metrics(t_s, pos, step_times(timeline), alt_m, "LOCAL_POSITION_NED")
        except MetricsError as exc:
            local_error = str(exc)
    truth_error = f"only {0 if truth is None else truth.count} ground-truth samples received"
    if truth is not None and estimate is not None and truth.count >= MIN_TRUTH_SAMPLES:
        try:
            offset_s = vehicle_clock_offset_s(timeline, local, estimate)
            _wait_recorded_until(truth, int((timeline.disarmed_ms / 1000.0 - offset_s) * 1e6))
            t_s, pos, _ = truth.arrays()
            metrics = compute_flight_metrics(t_s, pos, step_times(timeline, offset_s), alt_m,
                                             f"ground truth ({truth.key})")
            return metrics, local_metrics, offset_s
        except (AlignmentError, MetricsError) as exc:
            truth_error = str(exc)
    if local_metrics is None:
        raise ScriptError(f"cannot measure the flight: ground truth: {truth_error}; LOCAL_POSITION_NED: {local_error}")
    print(f"ground truth not usable ({truth_error}); figures from LOCAL_POSITION_NED", flush=True)
    return local_metrics, local_metrics, None


def fly_measured(stack: Stack, alt_m: float, hover_s: float, instance: int = 0,
                 url: str | None = None) -> DemoResult:
    """Connect to vehicle `instance` of the stack, fly, measure. ScriptError on any failure."""
    truth = estimate = None
    if stack.session is not None:
        truth = TruthRecorder(stack.session, instance)
        estimate = EstimateRecorder(stack.session, instance)
    try:
        gcs_url = url or f"udpin:127.0.0.1:{stack.config.ports.gcs}"
        vehicle: Vehicle = connect(gcs_url, sysid=1 + instance)
        local = LocalPositionRecorder()
        vehicle.listeners.append(local)
        try:
            vehicle.request_message_interval(MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED, LOCAL_POSITION_RATE_HZ)
            wall_start_s = time.monotonic()
            vehicle_start_ms = vehicle.time_boot_ms
            timeline = fly(vehicle, alt_m, hover_s)
            flight_wall_s = time.monotonic() - wall_start_s
            flight_vehicle_s = (vehicle.time_boot_ms - vehicle_start_ms) / 1000.0
            disarmed = not vehicle.armed
        finally:
            vehicle.conn.close()
        metrics, local_metrics, offset_s = measure(timeline, alt_m, truth, estimate, local)
    finally:
        for recorder in (truth, estimate):
            if recorder is not None:
                recorder.close()
    return DemoResult(alt_m, hover_s, timeline, metrics, local_metrics, disarmed, flight_vehicle_s, flight_wall_s,
                      offset_s)
