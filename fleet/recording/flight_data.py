"""What `sitl plot` draws, whatever the file: `FlightData`, built from a `sitl record`
recording here (truth as the actual, the estimate beside it) or from a .tlog by
fleet/recording/tlog_reader.py (the vehicle's estimate as the actual, no truth)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from contract import autopilot_keys
from contract import sitl_keys
from fleet.recording.reader import Recording
from fleet.recording.series import Series, StateSeries, state_series
from fleet.recording.setpoint_series import actuator_series, setpoint_series

MIN_ACTUAL_SAMPLES = 2          # fewer cannot draw a line


class PlotError(Exception):
    """Nothing to draw for this instance; the message says what the file holds."""


@dataclass
class Track:
    """Position and attitude of one source; each with its own times (a .tlog sends them in
    different messages)."""
    label: str                    # "truth", "estimate"
    pos_ned_m: Series             # (N, 3) m NED
    euler_rad: Series             # (M, 3) roll, pitch, yaw, rad (ZYX Euler of FRD -> NED)


@dataclass
class MotorCommands:
    values: Series                # (N, k) in `unit`
    unit: str                     # axis label
    labels: list[str]             # one per column


@dataclass
class FlightData:
    title: str
    actual: Track                 # truth (recording) or the vehicle's estimate (tlog)
    estimate: Track | None        # the estimate against the truth (recordings only)
    armed: Series                 # (N,) bool
    pos_sp_ned_m: Series          # (N, 3) m NED, NaN for axes not under position control
    euler_sp_rad: Series          # (N, 3) rad
    rotor_speed_rad_s: Series     # (N, k) rad/s; empty when not recorded
    motor_commands: MotorCommands | None
    no_truth_note: str | None = None      # why there is no estimate-truth comparison
    notes: list[str] = field(default_factory=list)   # summary panel lines
    warnings: list[str] = field(default_factory=list)   # what was skipped reading the file
    plan: object | None = None    # a PlanOverlay (fleet/recording/plan_overlay.py) drawn on the track


def track_of(label: str, state: StateSeries) -> Track:
    return Track(label, Series(state.t_s, state.pos_ned_m), Series(state.t_s, state.euler_rad))


def _recording_notes(recording: Recording, truth: StateSeries, estimate: StateSeries,
                     instance: int, extra: list[str]) -> list[str]:
    duration_s = truth.t_s[-1] - truth.t_s[0]
    lines = [f"sim time {truth.t_s[0]:.2f} .. {truth.t_s[-1]:.2f} s ({duration_s:.1f} s)",
             f"max height {np.nanmax(-truth.pos_ned_m[:, 2]):.2f} m (truth)",
             f"armed {truth.armed.mean() * 100:.0f} % of truth samples",
             f"estimate samples {len(estimate)}"] + extra + [""]
    own = f"/{instance}/"
    lines += [line for line in recording.sequences().summary_lines() if own in line]
    if recording.truncated_last_line:
        lines.append("(truncated last line skipped)")
    return lines


def flight_from_recording(recording: Recording, instance: int = 0) -> FlightData:
    """The instance's flight in a `sitl record` recording; PlotError without 2 usable truth
    samples of the instance."""
    truth_key = sitl_keys.truth_key(instance)
    truth = state_series(recording, truth_key)
    if len(truth) < MIN_ACTUAL_SAMPLES:
        skipped = sum(truth.counts.skipped.values())
        raise PlotError(f"{recording.path} holds {len(truth)} usable samples of {truth_key}"
                        + (f" ({skipped} malformed skipped)" if skipped else "")
                        + f" (keys: {', '.join(recording.keys()) or 'none'}); need at least "
                        f"{MIN_ACTUAL_SAMPLES} to plot")
    estimate = state_series(recording, autopilot_keys.estimate_key(instance))
    setpoints = setpoint_series(recording, instance)
    actuators = actuator_series(recording, instance)
    extra = [c.summary() for c in (truth.counts, estimate.counts, setpoints.counts,
                                   actuators.counts) if c.seen]
    if actuators.saturation_samples:
        extra.append("saturated " + ", ".join(f"{axis} {share * 100:.0f} %" for axis, share
                                              in actuators.saturated_share.items())
                     + f" of {actuators.saturation_samples} actuator samples")
    n_motors = actuators.motor_u.values.shape[1]
    commands = (MotorCommands(actuators.motor_u, "motor_u (0..1 of max rotor speed)",
                              [f"motor_u {k}" for k in range(n_motors)])
                if len(actuators.motor_u) else None)
    return FlightData(
        title=f"instance {instance}: {recording.path.name}",
        actual=track_of("truth", truth),
        estimate=track_of("estimate", estimate),
        armed=Series(truth.t_s, truth.armed),
        pos_sp_ned_m=setpoints.pos_sp_ned_m,
        euler_sp_rad=setpoints.euler_sp_rad,
        rotor_speed_rad_s=Series(truth.t_s, truth.rotor_rad_s),
        motor_commands=commands,
        notes=_recording_notes(recording, truth, estimate, instance, extra),
        warnings=["truncated last line skipped"] if recording.truncated_last_line else [],
    )

