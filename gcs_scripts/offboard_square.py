"""Arm in OFFBOARD, take off and fly a square with streamed position setpoints, then land.

    python -m gcs_scripts.offboard_square --url udpin:127.0.0.1:14550 --alt 5 --side 5

As a companion computer does it with PX4: SET_POSITION_TARGET_LOCAL_NED streams from the start
(PX4 accepts OFFBOARD only while setpoints arrive, and falls back to COM_OBL_RC_ACT when they stop
for COM_OF_LOSS_T), OFFBOARD is selected, the vehicle armed; each corner is held for --hold
seconds once reached; AUTO.LAND ends the flight. The stream follows vehicle time (one setpoint
every 50 ms of it, at least every 50 ms of wall time), so the script is right at any simulation
speed. Corners are north/east of where the vehicle stood, in its local frame (LOCAL_POSITION_NED).
"""

from __future__ import annotations

import argparse
import math
import time

from gcs_scripts import actions
from gcs_scripts.common import MAV, ScriptError, check_option_range, Vehicle, add_connection_arguments, connect, run_script

STREAM_PERIOD_VEHICLE_MS = 50  # 20 Hz of vehicle time, MAVSDK's offboard rate
STREAM_PERIOD_WALL_S = 0.05  # and at least 20 Hz of wall time when the vehicle clock is slow
LOCAL_POSITION_RATE_HZ = 10.0  # LOCAL_POSITION_NED is 1 Hz by default (PX4's normal mode)
PRE_STREAM_S = 1.0  # vehicle seconds of setpoints before asking for OFFBOARD
REACH_TOLERANCE_M = 0.3  # a corner counts as reached this close (3D)
REACH_TIMEOUT_S = 30.0  # vehicle seconds to reach one corner (PX4's offboard test allows 30 s)
LAND_TIMEOUT_S = 60.0  # vehicle seconds from the land command to touchdown
POSITION_ONLY = (  # type_mask: position and yaw used; velocity, acceleration, yaw rate ignored
    MAV.POSITION_TARGET_TYPEMASK_VX_IGNORE | MAV.POSITION_TARGET_TYPEMASK_VY_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_VZ_IGNORE | MAV.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_AY_IGNORE | MAV.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | MAV.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)


class PositionStream:
    """Sends the current position setpoint whenever a message arrives and one is due (a Vehicle
    listener), so the stream goes on during every wait of the script."""

    def __init__(self, vehicle: Vehicle, target_ned_m: tuple[float, float, float]) -> None:
        self.vehicle = vehicle
        self.target_ned_m = target_ned_m
        self.sent = 0
        self._last_vehicle_ms: int | None = None
        self._last_wall_s = 0.0
        self._listener = lambda msg: self.send_if_due()
        vehicle.listeners.append(self._listener)

    def stop(self) -> None:
        self.vehicle.listeners.remove(self._listener)

    def send_if_due(self) -> None:
        v = self.vehicle
        now_wall_s = time.monotonic()
        vehicle_due = v.time_boot_ms is not None and (
            self._last_vehicle_ms is None or v.time_boot_ms - self._last_vehicle_ms >= STREAM_PERIOD_VEHICLE_MS)
        if not (vehicle_due or now_wall_s - self._last_wall_s >= STREAM_PERIOD_WALL_S):
            return
        north, east, down = self.target_ned_m
        v.conn.mav.set_position_target_local_ned_send(
            v.time_boot_ms or 0,  # time_boot_ms: the sender's clock (not used by PX4)
            v.sysid,  # target_system
            v.compid,  # target_component
            MAV.MAV_FRAME_LOCAL_NED,  # coordinate_frame: the vehicle's local frame, NED
            POSITION_ONLY,  # type_mask
            north, east, down,  # x, y, z: position, m
            0.0, 0.0, 0.0,  # vx, vy, vz: ignored
            0.0, 0.0, 0.0,  # afx, afy, afz: ignored
            0.0,  # yaw, rad: face north
            0.0,  # yaw_rate: ignored
        )
        self.sent += 1
        self._last_vehicle_ms, self._last_wall_s = v.time_boot_ms, now_wall_s


def check_arguments(alt_m: float, side_m: float, hold_s: float) -> None:
    check_option_range("alt", alt_m, 1.0, 100.0, "m")
    check_option_range("side", side_m, 1.0, 100.0, "m")
    check_option_range("hold", hold_s, 0.0, 60.0, "s")


def local_position(vehicle: Vehicle) -> tuple[float, float, float]:
    lpos = vehicle.last["LOCAL_POSITION_NED"]
    return (lpos.x, lpos.y, lpos.z)


def fly_to(vehicle: Vehicle, stream: PositionStream, target_ned_m: tuple[float, float, float], name: str) -> None:
    stream.target_ned_m = target_ned_m
    vehicle.step(f"flying to {name} (north {target_ned_m[0]:.1f} m, east {target_ned_m[1]:.1f} m, "
                 f"down {target_ned_m[2]:.1f} m)")

    def distance_m() -> float:
        return math.dist(local_position(vehicle), target_ned_m)

    vehicle.wait(f"{name} within {REACH_TOLERANCE_M:g} m", lambda: distance_m() <= REACH_TOLERANCE_M,
                 REACH_TIMEOUT_S, lambda: f"{distance_m():.2f} m away, mode {vehicle.mode_name}")
    vehicle.step(f"reached {name} ({distance_m():.2f} m)")


def fly(vehicle: Vehicle, alt_m: float, side_m: float, hold_s: float) -> int:
    """The whole flight on a connected vehicle, with arguments check_arguments has passed (main
    checks them before connecting); returns the setpoints sent. ScriptError at the first failed step."""
    if vehicle.armed:
        raise ScriptError("vehicle is already armed; land and disarm it first")
    actions.wait_position_estimate(vehicle)
    vehicle.request_message_interval(MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED, LOCAL_POSITION_RATE_HZ)
    vehicle.wait("a local position (LOCAL_POSITION_NED)", lambda: "LOCAL_POSITION_NED" in vehicle.last, 10.0)
    n0, e0, d0 = local_position(vehicle)
    above = (n0, e0, d0 - alt_m)
    stream = PositionStream(vehicle, above)
    vehicle.step(f"streaming setpoints {alt_m:g} m above the start")
    vehicle.sleep(PRE_STREAM_S)
    actions.set_mode(vehicle, "OFFBOARD")
    actions.arm(vehicle)
    fly_to(vehicle, stream, above, "the takeoff point")
    corners = ((side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0))
    for k, (north, east) in enumerate(corners, start=1):
        fly_to(vehicle, stream, (n0 + north, e0 + east, d0 - alt_m), f"corner {k}")
        vehicle.sleep(hold_s)
    actions.land(vehicle)
    stream.stop()                      # AUTO.LAND flies now: the stream may end
    actions.wait_landed(vehicle, LAND_TIMEOUT_S)
    actions.wait_auto_disarm(vehicle)
    return stream.sent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("--alt", type=float, default=5.0, help="flight altitude above the start, m")
    parser.add_argument("--side", type=float, default=5.0, help="side of the square, m")
    parser.add_argument("--hold", type=float, default=1.0, help="hold at each corner, vehicle seconds")
    args = parser.parse_args()
    check_arguments(args.alt, args.side, args.hold)
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    sent = fly(vehicle, args.alt, args.side, args.hold)
    vehicle.step(f"done: square of {args.side:g} m at {args.alt:g} m, {sent} setpoints sent")


if __name__ == "__main__":
    run_script(main)
