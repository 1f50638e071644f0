"""Arm, take off, hover, land and wait for the automatic disarm.

    python -m gcs_scripts.takeoff_hover_land --url udpin:127.0.0.1:14550 --alt 10 --hover 10

Durations are vehicle time, so the script is right at any simulation speed. `fly()` is the same
flight as a function (used by `sitl demo`); it returns the vehicle times of each step.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

from gcs_scripts import actions
from gcs_scripts.common import ScriptError, check_option_range, Vehicle, add_connection_arguments, connect, run_script

LAND_SPEED_BOUND_M_S = 0.4  # slowest descent the landing timeout allows for (PX4 MPC_LAND_SPEED is 0.7)
LAND_MARGIN_S = 20.0  # extra vehicle seconds for the final slow-down, touchdown detection


@dataclass
class FlightTimeline:
    """Vehicle times (autopilot time_boot_ms, ms) of each step of the flight."""

    armed_ms: int
    takeoff_command_ms: int
    reached_ms: int
    hover_start_ms: int
    hover_end_ms: int
    land_command_ms: int
    landed_ms: int
    disarmed_ms: int


def check_flight_arguments(alt_m: float, hover_s: float) -> None:
    check_option_range("alt", alt_m, 1.0, 100.0, "m")
    check_option_range("hover", hover_s, 0.0, 600.0, "s")


def fly(vehicle: Vehicle, alt_m: float, hover_s: float) -> FlightTimeline:
    """The whole flight on a connected vehicle; raises ScriptError at the first failed step."""
    check_flight_arguments(alt_m, hover_s)
    if vehicle.armed:
        raise ScriptError("vehicle is already armed; land and disarm it first")
    actions.wait_position_estimate(vehicle)
    actions.arm(vehicle)
    armed_ms = vehicle.time_boot_ms
    takeoff_command_ms = vehicle.time_boot_ms
    actions.takeoff(vehicle, alt_m)
    reached_ms = vehicle.time_boot_ms
    vehicle.step(f"hovering {hover_s:g} s")
    hover_start_ms = vehicle.time_boot_ms
    vehicle.sleep(hover_s)
    hover_end_ms = vehicle.time_boot_ms
    land_command_ms = vehicle.time_boot_ms
    actions.land(vehicle)
    actions.wait_landed(vehicle, alt_m / LAND_SPEED_BOUND_M_S + LAND_MARGIN_S)
    landed_ms = vehicle.time_boot_ms
    actions.wait_auto_disarm(vehicle)
    return FlightTimeline(armed_ms, takeoff_command_ms, reached_ms, hover_start_ms, hover_end_ms,
                          land_command_ms, landed_ms, vehicle.time_boot_ms)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("--alt", type=float, default=10.0, help="takeoff altitude above home, m")
    parser.add_argument("--hover", type=float, default=10.0, help="hover duration, vehicle seconds")
    args = parser.parse_args()
    check_flight_arguments(args.alt, args.hover)
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    timeline = fly(vehicle, args.alt, args.hover)
    flight_s = (timeline.disarmed_ms - timeline.armed_ms) / 1000.0
    vehicle.step(f"done: flight of {flight_s:.1f} s from arming to disarm")


if __name__ == "__main__":
    run_script(main)
