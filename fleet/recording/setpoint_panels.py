"""Panels of the controller against the actual state: position setpoint vs actual (north,
east, height), roll / pitch setpoint vs actual attitude, motor speeds with motor commands."""

from __future__ import annotations

import numpy as np

from fleet.recording.flight_data import FlightData
from fleet.recording.state_panels import LEGEND, say, shade_armed

NO_SETPOINT = "no setpoint recorded"


def position_setpoint_panel(ax, flight: FlightData) -> None:
    label = flight.actual.label
    ax.set(title=f"position: setpoint (dashed) vs {label}", xlabel="sim time (s)",
           ylabel="position (m)")
    sp, pos = flight.pos_sp_ned_m, flight.actual.pos_ned_m
    if not len(sp):
        say(ax, NO_SETPOINT)
        return
    for axis, (name, sign) in enumerate((("north", 1.0), ("east", 1.0), ("height", -1.0))):
        line, = ax.plot(pos.t_s, sign * pos.values[:, axis], label=f"{name} {label}")
        ax.plot(sp.t_s, sign * sp.values[:, axis], "--", color=line.get_color(),
                label=f"{name} setpoint")
    shade_armed(ax, flight)
    ax.legend(ncol=3, **LEGEND)


def attitude_setpoint_panel(ax, flight: FlightData) -> None:
    label = flight.actual.label
    ax.set(title=f"roll / pitch: setpoint (dashed) vs {label}", xlabel="sim time (s)",
           ylabel="angle (deg)")
    sp, att = flight.euler_sp_rad, flight.actual.euler_rad
    if not len(sp):
        say(ax, NO_SETPOINT)
        return
    for axis, name in enumerate(("roll", "pitch")):
        line, = ax.plot(att.t_s, np.degrees(att.values[:, axis]), label=f"{name} {label}")
        ax.plot(sp.t_s, np.degrees(sp.values[:, axis]), "--", color=line.get_color(),
                label=f"{name} setpoint")
    ax.legend(ncol=2, **LEGEND)


def motor_panel(ax, flight: FlightData) -> None:
    """Rotor speeds (rad/s) on the left axis and the commands on a right axis; the commands
    alone on the left axis when no speed was recorded (a .tlog's PWM)."""
    speeds, commands = flight.rotor_speed_rad_s, flight.motor_commands
    ax.set(title="motors", xlabel="sim time (s)")
    has_speed = len(speeds) > 0 and speeds.values.shape[1] > 0
    if not has_speed and commands is None:
        say(ax, "no motor data recorded")
        return
    handles = []
    if has_speed:
        ax.set_ylabel("rotor speed (rad/s)")
        for rotor in range(speeds.values.shape[1]):
            handles += ax.plot(speeds.t_s, speeds.values[:, rotor], label=f"rotor {rotor}")
    if commands is not None:
        command_ax = ax.twinx() if has_speed else ax
        command_ax.set_ylabel(commands.unit)
        style = ":" if has_speed else "-"
        for column, name in enumerate(commands.labels):
            handles += command_ax.plot(commands.values.t_s, commands.values.values[:, column],
                                       style, linewidth=1.0, label=name)
    ax.legend(handles=handles, ncol=2, **LEGEND)
