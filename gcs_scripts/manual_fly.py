"""Fly by virtual joystick: arm in POSCTL, climb on the throttle, sticks forward, centre, land.

    python -m gcs_scripts.manual_fly --url udpin:127.0.0.1:14550 --alt 5 --forward 3

As QGroundControl's virtual joystick does it with PX4: MANUAL_CONTROL streams on wall time (25 Hz)
from the start, x pitch and y roll in [-1000, 1000], z throttle in [0, 1000] with 500 centred, r
yaw. POSCTL is selected and the vehicle armed with the throttle low (PX4 refuses "throttle above
center"); the throttle climbs it to --alt above the start (centred sticks then hold the position
and altitude), full forward pitch flies MPC_VEL_MANUAL for --forward vehicle seconds, centred
sticks stop it, AUTO.LAND lands it. The stream runs until the vehicle has disarmed: stopping it in
the air is a manual control loss (NAV_RCL_ACT, PX4's default Return).
"""

from __future__ import annotations

import argparse
import math
import time

from gcs_scripts import actions
from gcs_scripts.common import ScriptError, check_option_range, Vehicle, add_connection_arguments, connect, run_script

STICK_PERIOD_WALL_S = 0.04  # 25 Hz of wall time, as a joystick sends
THROTTLE_LOW, THROTTLE_CENTRE, THROTTLE_CLIMB = 0, 500, 800  # MANUAL_CONTROL.z for PX4: 0..1000
PITCH_FULL_FORWARD = 1000  # MANUAL_CONTROL.x
CLIMB_TIMEOUT_S = 30.0  # vehicle seconds to reach --alt
STOP_SPEED_M_S = 0.3  # centred sticks: stopped below this horizontal speed
STOP_TIMEOUT_S = 15.0
LAND_TIMEOUT_S = 60.0  # vehicle seconds from the land command to touchdown


class StickStream:
    """Sends MANUAL_CONTROL with the current sticks every STICK_PERIOD_WALL_S of wall time whenever a
    message arrives (a Vehicle listener), so the stream goes on during every wait of the script."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.x, self.y, self.z, self.r = 0, 0, THROTTLE_LOW, 0
        self.sent = 0
        self._last_wall_s = 0.0
        self._listener = lambda msg: self.send_if_due()
        vehicle.listeners.append(self._listener)

    def set(self, x: int = 0, y: int = 0, z: int = THROTTLE_CENTRE, r: int = 0) -> None:
        self.x, self.y, self.z, self.r = x, y, z, r
        self.send_if_due(force=True)

    def stop(self) -> None:
        self.vehicle.listeners.remove(self._listener)

    def send_if_due(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_wall_s < STICK_PERIOD_WALL_S:
            return
        self.vehicle.conn.mav.manual_control_send(
            self.vehicle.sysid,  # target: the vehicle's system id
            self.x,  # x: pitch, -1000 back .. 1000 forward
            self.y,  # y: roll, -1000 left .. 1000 right
            self.z,  # z: throttle, 0 .. 1000 (PX4: 500 is centred)
            self.r,  # r: yaw, -1000 .. 1000 clockwise
            0,  # buttons: none pressed
        )
        self.sent += 1
        self._last_wall_s = now


def check_arguments(alt_m: float, forward_s: float) -> None:
    check_option_range("alt", alt_m, 1.0, 100.0, "m")
    check_option_range("forward", forward_s, 0.0, 60.0, "s")


def horizontal_speed_m_s(vehicle: Vehicle) -> float:
    pos = vehicle.last.get("GLOBAL_POSITION_INT")
    return math.nan if pos is None else math.hypot(pos.vx, pos.vy) / 100.0   # cm/s -> m/s


def fly(vehicle: Vehicle, alt_m: float, forward_s: float) -> int:
    """The whole flight on a connected vehicle (arguments checked); returns the samples sent."""
    if vehicle.armed:
        raise ScriptError("vehicle is already armed; land and disarm it first")
    actions.wait_position_estimate(vehicle)
    sticks = StickStream(vehicle)
    vehicle.step("streaming MANUAL_CONTROL, throttle low")
    vehicle.sleep(0.5)
    actions.set_mode(vehicle, "POSCTL")
    actions.arm(vehicle)
    sticks.set(z=THROTTLE_CLIMB)
    vehicle.step(f"throttle up to {alt_m:g} m")
    vehicle.wait(f"{alt_m:g} m above home", lambda: (vehicle.relative_alt_m or 0.0) >= alt_m, CLIMB_TIMEOUT_S,
                 lambda: f"at {vehicle.relative_alt_m} m, mode {vehicle.mode_name}")
    sticks.set()
    vehicle.step("sticks centred: holding")
    vehicle.sleep(2.0)
    sticks.set(x=PITCH_FULL_FORWARD)
    vehicle.step(f"pitch stick forward for {forward_s:g} s")
    vehicle.sleep(forward_s)
    vehicle.step(f"forward at {horizontal_speed_m_s(vehicle):.1f} m/s; sticks centred")
    sticks.set()
    vehicle.wait("stopped", lambda: horizontal_speed_m_s(vehicle) < STOP_SPEED_M_S, STOP_TIMEOUT_S,
                 lambda: f"{horizontal_speed_m_s(vehicle):.2f} m/s")
    actions.land(vehicle)
    actions.wait_landed(vehicle, LAND_TIMEOUT_S)
    actions.wait_auto_disarm(vehicle)
    sticks.stop()                      # disarmed: the stream may end
    return sticks.sent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("--alt", type=float, default=5.0, help="climb to this height above the start, m")
    parser.add_argument("--forward", type=float, default=3.0, help="full forward stick, vehicle seconds")
    args = parser.parse_args()
    check_arguments(args.alt, args.forward)
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    sent = fly(vehicle, args.alt, args.forward)
    vehicle.step(f"done: {sent} MANUAL_CONTROL samples sent")


if __name__ == "__main__":
    run_script(main)
