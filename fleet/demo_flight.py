"""The demo flight on a running stack, measured: arm, take off, hover, land, auto-disarm.

The flight itself is gcs_scripts.takeoff_hover_land.fly over the stack's MAVLink GCS port. While
it flies, the simulator's ground truth (Zenoh `sitl/{i}/truth`) and the autopilot's
LOCAL_POSITION_NED are recorded; the figures are computed from ground truth when it arrived,
else from LOCAL_POSITION_NED. Beside them: the control error (the estimate about the takeoff
point, from LOCAL_POSITION_NED) and the navigation error over the hover (truth - estimate,
geodetic, fleet/navigation_error.py), so a hover figure against truth can be told apart into
controller and sensors. Used by `sitl demo`, the flight-quality tests and the benchmark.

Clocks: the step times are vehicle time (the autopilot's time_boot_ms), which in lockstep is the
simulation time of the HIL_SENSOR behind it (docs/commander.md "Time"), the clock of the ground
truth's time_usec; so ground truth is read at the step times as they are.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

from contract import ports
from contract.autopilot_keys import estimate_key
from contract.sitl_keys import truth_key
from fleet.flight_metrics import FlightMetrics, MetricsError, StepTimes, compute_flight_metrics
from fleet.navigation_error import GeodeticRecorder, NavigationError, navigation_error
from fleet.stack import Stack
from fleet.truth_recorder import PositionRecorder, TruthRecorder
from gcs_scripts.common import MAV, ScriptError, Vehicle, connect
from gcs_scripts.takeoff_hover_land import FlightTimeline, fly

TRUTH_TAIL_WAIT_S = 3.0  # wall seconds to wait for the truth samples up to the disarm to arrive
MIN_TRUTH_SAMPLES = 100  # fewer than this (2 s at 50 Hz) and ground truth is not used
# asked of the autopilot (its GCS default is 1 Hz, as PX4's): the own-estimate figures (and the
# fallback ones without ground truth) need the hover window sampled as densely as the truth
LOCAL_POSITION_RATE_HZ = 50.0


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
    navigation: NavigationError | None = None  # truth - estimate over the hover; None without both

    @property
    def real_time_factor(self) -> float:
        return self.flight_vehicle_s / self.flight_wall_s if self.flight_wall_s > 0 else float("nan")

    def summary_lines(self) -> list[str]:
        lines = list(self.metrics.lines())
        if self.local_metrics is not None and self.metrics.source != self.local_metrics.source:
            lm = self.local_metrics
            lines.append(
                f"autopilot's own estimate (LOCAL_POSITION_NED): hover RMS horizontal {lm.hover_rms_horizontal_m:.3f} m, "
                f"vertical {lm.hover_rms_vertical_m:.3f} m, landing distance {lm.landing_distance_m:.3f} m "
                "(the control error)"
            )
        if self.navigation is not None:
            lines.append(self.navigation.line("hover"))
        lines.append(f"disarmed after landing: {'yes' if self.disarmed else 'no'}")
        lines.append(
            f"real-time factor: {self.real_time_factor:.1f}x ({self.flight_vehicle_s:.1f} s of flight in "
            f"{self.flight_wall_s:.1f} s wall)"
        )
        return lines


def step_times(timeline: FlightTimeline) -> StepTimes:
    """The flight's step times, s of vehicle time (= simulation time)."""
    return StepTimes(
        takeoff_command_s=timeline.takeoff_command_ms / 1000.0,
        hover_start_s=timeline.hover_start_ms / 1000.0,
        hover_end_s=timeline.hover_end_ms / 1000.0,
        land_command_s=timeline.land_command_ms / 1000.0,
    )


def _wait_recorded_until(recorder: PositionRecorder, t_us: int) -> None:
    deadline = time.monotonic() + TRUTH_TAIL_WAIT_S
    while time.monotonic() < deadline:
        latest = recorder.latest()
        if latest is not None and latest[0] >= t_us:
            return
        time.sleep(0.02)


def measure(timeline: FlightTimeline, alt_m: float, truth: TruthRecorder | None,
            local: LocalPositionRecorder) -> tuple[FlightMetrics, FlightMetrics | None]:
    """(preferred metrics, LOCAL_POSITION_NED metrics or None).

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
    if truth is not None and truth.count >= MIN_TRUTH_SAMPLES:
        try:
            _wait_recorded_until(truth, timeline.disarmed_ms * 1000)
            t_s, pos, _ = truth.arrays()
            metrics = compute_flight_metrics(t_s, pos, step_times(timeline), alt_m, f"ground truth ({truth.key})")
            return metrics, local_metrics
        except MetricsError as exc:
            truth_error = str(exc)
    if local_metrics is None:
        raise ScriptError(f"cannot measure the flight: ground truth: {truth_error}; LOCAL_POSITION_NED: {local_error}")
    print(f"ground truth not usable ({truth_error}); figures from LOCAL_POSITION_NED", flush=True)
    return local_metrics, local_metrics


def fly_measured(stack: Stack, alt_m: float, hover_s: float, instance: int = 0,
                 url: str | None = None) -> DemoResult:
    """Connect to vehicle `instance` of the stack, fly, measure. ScriptError on any failure."""
    truth = TruthRecorder(stack.session, instance) if stack.session is not None else None
    geodetic = ([GeodeticRecorder(stack.session, truth_key(instance)),
                 GeodeticRecorder(stack.session, estimate_key(instance))] if stack.session is not None else [])
    try:
        gcs_url = url or f"udpin:127.0.0.1:{stack.config.ports.gcs}"
        vehicle: Vehicle = connect(gcs_url, sysid=ports.system_id(instance))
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
        metrics, local_metrics = measure(timeline, alt_m, truth, local)
        steps = step_times(timeline)
        navigation = (navigation_error(geodetic[0].rows(), geodetic[1].rows(), steps.hover_start_s, steps.hover_end_s)
                      if geodetic else None)
    finally:
        for recorder in ([truth] if truth is not None else []) + geodetic:
            recorder.close()
    return DemoResult(alt_m, hover_s, timeline, metrics, local_metrics, disarmed, flight_vehicle_s, flight_wall_s,
                      navigation)
