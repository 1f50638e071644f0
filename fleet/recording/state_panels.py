"""Panels of the actual state: height, horizontal track, attitude, estimate error, summary.
Each takes a matplotlib Axes and the FlightData (fleet/recording/flight_data.py)."""

from __future__ import annotations

import numpy as np

from fleet.recording.flight_data import FlightData
from fleet.recording.plan_overlay import draw_overlay

LEGEND = {"loc": "best", "fontsize": "small"}


def say(ax, text: str) -> None:
    """A panel with nothing to draw says why, in its middle."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.35")


def shade_armed(ax, flight: FlightData) -> None:
    """Armed time shaded; each armed sample holds until the next one (the last one until the
    end of the actual position)."""
    armed = flight.armed
    if not len(armed) or not armed.values.any():
        return
    t_s, values = armed.t_s, armed.values
    end_s = flight.actual.pos_ned_m.t_s[-1] if len(flight.actual.pos_ned_m) else t_s[-1]
    if end_s > t_s[-1]:
        t_s, values = np.append(t_s, end_s), np.append(values, values[-1])
    ax.fill_between(t_s, 0, 1, where=values, transform=ax.get_xaxis_transform(),
                    color="tab:red", alpha=0.08, step="post", label="armed")


def height_panel(ax, flight: FlightData) -> None:
    ax.set(title="height (up = -down NED)", xlabel="sim time (s)", ylabel="height (m)")
    pos = flight.actual.pos_ned_m
    if not len(pos):
        say(ax, f"no {flight.actual.label} position")
        return
    ax.plot(pos.t_s, -pos.values[:, 2], label=flight.actual.label)
    if flight.estimate is not None and len(flight.estimate.pos_ned_m):
        est = flight.estimate.pos_ned_m
        ax.plot(est.t_s, -est.values[:, 2], "--", label=flight.estimate.label)
    sp = flight.pos_sp_ned_m
    if len(sp) and np.isfinite(sp.values[:, 2]).any():
        ax.plot(sp.t_s, -sp.values[:, 2], ":", color="k", label="setpoint")
    shade_armed(ax, flight)
    ax.legend(**LEGEND)


def track_panel(ax, flight: FlightData) -> None:
    ax.set(title="horizontal track", xlabel="east (m)", ylabel="north (m)")
    pos = flight.actual.pos_ned_m
    if not len(pos):
        say(ax, f"no {flight.actual.label} position")
        return
    ax.plot(pos.values[:, 1], pos.values[:, 0], label=flight.actual.label)
    if flight.estimate is not None and len(flight.estimate.pos_ned_m):
        est = flight.estimate.pos_ned_m.values
        ax.plot(est[:, 1], est[:, 0], "--", label=flight.estimate.label)
    sp = flight.pos_sp_ned_m.values
    held = np.isfinite(sp[:, :2]).all(axis=1) if len(sp) else np.zeros(0, dtype=bool)
    if held.any():
        ax.plot(sp[:, 1], sp[:, 0], ":", color="k", label="setpoint")
        last = sp[held][-1]
        ax.plot(last[1], last[0], "x", color="k", label="last setpoint")
    ax.plot(pos.values[0, 1], pos.values[0, 0], "o", color="tab:green", label="start")
    if flight.plan is not None:
        draw_overlay(ax, flight.plan)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(**LEGEND)


def attitude_panel(ax, flight: FlightData) -> None:
    ax.set(title="attitude (ZYX Euler angles)", xlabel="sim time (s)", ylabel="angle (deg)")
    att = flight.actual.euler_rad
    if not len(att):
        say(ax, f"no {flight.actual.label} attitude")
        return
    est = flight.estimate.euler_rad if flight.estimate is not None else None
    for axis, name in enumerate(("roll", "pitch", "yaw")):
        line, = ax.plot(att.t_s, np.degrees(att.values[:, axis]),
                        label=f"{name} {flight.actual.label}")
        if est is not None and len(est):
            ax.plot(est.t_s, np.degrees(est.values[:, axis]), "--", color=line.get_color(),
                    label=f"{name} {flight.estimate.label}")
    ax.legend(ncol=3, **LEGEND)


def error_panel(ax, flight: FlightData) -> None:
    ax.set(title="estimate - truth position", xlabel="sim time (s)", ylabel="error (m)")
    if flight.no_truth_note:
        say(ax, flight.no_truth_note)
        return
    truth = flight.actual.pos_ned_m
    est = flight.estimate.pos_ned_m if flight.estimate is not None else None
    if est is None or len(est) < 2 or len(truth) < 2:
        say(ax, "no estimate recorded")
        return
    for axis, name in enumerate(("north", "east", "down")):
        truth_at_estimate_m = np.interp(est.t_s, truth.t_s, truth.values[:, axis])
        ax.plot(est.t_s, est.values[:, axis] - truth_at_estimate_m, label=name)
    ax.legend(**LEGEND)


def summary_panel(ax, flight: FlightData) -> None:
    ax.axis("off")
    ax.text(0.0, 1.0, "\n".join(flight.notes), va="top", ha="left", family="monospace",
            fontsize="small", transform=ax.transAxes)
