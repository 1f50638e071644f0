"""One PNG of a recorded flight of one instance (matplotlib, Agg backend).

Panels: height vs time (truth and estimate, armed time shaded), horizontal track N/E, attitude
roll/pitch/yaw from q_wxyz, estimate minus truth position error (no setpoint is published over
Zenoh, so the estimate is what the truth is compared against), motor speeds from rotor_rad_s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sitl.recording.reader import Recording
from sitl.recording.series import ESTIMATE_KEY, TRUTH_KEY, StateSeries, state_series

FIGURE_SIZE_IN = (13.0, 11.0)   # inches
FIGURE_DPI = 100


class PlotError(Exception):
    """Nothing to draw for this instance; the message says what the recording holds."""


def _height_panel(ax, truth: StateSeries, estimate: StateSeries) -> None:
    ax.plot(truth.t_s, -truth.pos_ned_m[:, 2], label="truth")
    if len(estimate):
        ax.plot(estimate.t_s, -estimate.pos_ned_m[:, 2], "--", label="estimate")
    if truth.armed.any():
        ax.fill_between(truth.t_s, 0, 1, where=truth.armed, transform=ax.get_xaxis_transform(),
                        color="tab:red", alpha=0.08, label="armed")
    ax.set(title="height (up = -down NED)", xlabel="sim time (s)", ylabel="height (m)")
    ax.legend(loc="best", fontsize="small")


def _track_panel(ax, truth: StateSeries, estimate: StateSeries) -> None:
    ax.plot(truth.pos_ned_m[:, 1], truth.pos_ned_m[:, 0], label="truth")
    if len(estimate):
        ax.plot(estimate.pos_ned_m[:, 1], estimate.pos_ned_m[:, 0], "--", label="estimate")
    ax.plot(truth.pos_ned_m[0, 1], truth.pos_ned_m[0, 0], "o", color="tab:green", label="start")
    ax.set(title="horizontal track", xlabel="east (m)", ylabel="north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize="small")


def _attitude_panel(ax, truth: StateSeries, estimate: StateSeries) -> None:
    for axis, name in enumerate(("roll", "pitch", "yaw")):
        line, = ax.plot(truth.t_s, np.degrees(truth.euler_rad[:, axis]), label=f"{name} truth")
        if len(estimate):
            ax.plot(estimate.t_s, np.degrees(estimate.euler_rad[:, axis]), "--",
                    color=line.get_color(), label=f"{name} estimate")
    ax.set(title="attitude (ZYX Euler of q_wxyz)", xlabel="sim time (s)", ylabel="angle (deg)")
    ax.legend(loc="best", fontsize="small", ncol=3)


def _error_panel(ax, truth: StateSeries, estimate: StateSeries) -> None:
    ax.set(title="estimate - truth position", xlabel="sim time (s)", ylabel="error (m)")
    if len(estimate) < 2 or len(truth) < 2:
        ax.text(0.5, 0.5, "no estimate recorded", ha="center", va="center", transform=ax.transAxes)
        return
    for axis, name in enumerate(("north", "east", "down")):
        truth_at_estimate_m = np.interp(estimate.t_s, truth.t_s, truth.pos_ned_m[:, axis])
        ax.plot(estimate.t_s, estimate.pos_ned_m[:, axis] - truth_at_estimate_m, label=name)
    ax.legend(loc="best", fontsize="small")


def _motor_panel(ax, truth: StateSeries) -> None:
    for rotor in range(truth.rotor_rad_s.shape[1]):
        ax.plot(truth.t_s, truth.rotor_rad_s[:, rotor], label=f"rotor {rotor}")
    ax.set(title="motor speeds", xlabel="sim time (s)", ylabel="rotor speed (rad/s)")
    if truth.rotor_rad_s.shape[1]:
        ax.legend(loc="best", fontsize="small", ncol=2)


def plot_flight(recording: Recording, out_path, instance: int = 0) -> Path:
    """Draw instance's flight from `recording` into the PNG `out_path`; PlotError if the
    recording has no ground truth of that instance."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    truth_key = TRUTH_KEY.format(instance=instance)
    truth = state_series(recording, truth_key)
    if len(truth) < 2:
        raise PlotError(f"{recording.path} holds {len(truth)} samples of {truth_key} (keys: "
                        f"{', '.join(recording.keys()) or 'none'}); need at least 2 to plot")
    estimate = state_series(recording, ESTIMATE_KEY.format(instance=instance))
    fig, axes = plt.subplots(3, 2, figsize=FIGURE_SIZE_IN)
    try:
        _height_panel(axes[0, 0], truth, estimate)
        _track_panel(axes[0, 1], truth, estimate)
        _attitude_panel(axes[1, 0], truth, estimate)
        _error_panel(axes[1, 1], truth, estimate)
        _motor_panel(axes[2, 0], truth)
        _summary_panel(axes[2, 1], recording, truth, estimate, instance)
        fig.suptitle(f"instance {instance}: {recording.path.name}")
        fig.tight_layout()
        out_path = Path(out_path)
        fig.savefig(out_path, dpi=FIGURE_DPI, format="png")
    finally:
        plt.close(fig)
    return out_path


def _summary_panel(ax, recording: Recording, truth: StateSeries, estimate: StateSeries,
                   instance: int) -> None:
    ax.axis("off")
    duration_s = truth.t_s[-1] - truth.t_s[0]
    lines = [f"sim time {truth.t_s[0]:.2f} .. {truth.t_s[-1]:.2f} s ({duration_s:.1f} s)",
             f"max height {np.nanmax(-truth.pos_ned_m[:, 2]):.2f} m (truth)",
             f"armed {truth.armed.mean() * 100:.0f} % of truth samples",
             f"estimate samples {len(estimate)}", ""]
    own = f"/{instance}/"
    lines += [line for line in recording.sequences().summary_lines() if own in line]
    if recording.truncated_last_line:
        lines.append("(truncated last line skipped)")
    ax.text(0.0, 1.0, "\n".join(lines), va="top", ha="left", family="monospace",
            fontsize="small", transform=ax.transAxes)
