"""Vehicle actions shared by the scripts: arm, disarm, change mode, take off, land.

Each sends one acknowledged COMMAND_LONG (every parameter commented, meanings from MAVLink
common.xml and PX4's handling of it) and then waits, bounded in vehicle time, for the vehicle
to show the result (HEARTBEAT armed flag, custom mode, altitude, landed state).
"""

from __future__ import annotations

import math

from gcs_scripts.common import MAV, PX4_MODES, ScriptError, Vehicle, result_name

ARM_RETRY_VEHICLE_S = 1.0  # wait between two arming attempts refused by pre-arm checks
STATE_CHANGE_TIMEOUT_S = 5.0  # vehicle seconds for an accepted command to show in HEARTBEAT
AUTO_DISARM_TIMEOUT_S = 15.0  # vehicle seconds from touchdown to auto-disarm (PX4 COM_DISARM_LAND 2 s)
PARAM_FORCE_ARM_DISARM = 21196.0  # MAV_CMD_COMPONENT_ARM_DISARM param2 magic to force (common.xml)


def _altitude_text(vehicle: Vehicle) -> str:
    alt = vehicle.relative_alt_m
    return "altitude unknown" if alt is None else f"altitude {alt:.2f} m"


def send_arm_disarm(vehicle: Vehicle, arm: bool, force: bool = False) -> int:
    """MAV_CMD_COMPONENT_ARM_DISARM once (with resends until acknowledged); returns MAV_RESULT."""
    return vehicle.command_long(
        MAV.MAV_CMD_COMPONENT_ARM_DISARM,
        (
            1.0 if arm else 0.0,  # param1: 1 = arm, 0 = disarm
            PARAM_FORCE_ARM_DISARM if force else 0.0,  # param2: 21196 = force (skip checks), 0 = normal
            0,  # param3: unused
            0,  # param4: unused
            0,  # param5: unused
            0,  # param6: unused
            0,  # param7: unused
        ),
        "arm" if arm else "disarm",
    )


def arm(vehicle: Vehicle, timeout_s: float = 60.0) -> None:
    """Arm, retrying each vehicle second while pre-arm checks refuse; wait for the armed flag."""
    start_s = vehicle.time_s
    vehicle.step("arming")
    while True:
        result = send_arm_disarm(vehicle, arm=True)
        if result == MAV.MAV_RESULT_ACCEPTED:
            break
        waited_s = vehicle.time_s - start_s
        if waited_s + ARM_RETRY_VEHICLE_S > timeout_s:
            raise ScriptError(
                f"arming refused for {waited_s:.1f} s (vehicle time): {result_name(result)}{vehicle.refusal_reason()}"
            )
        vehicle.step(f"arming refused ({result_name(result)}){vehicle.refusal_reason()}; retrying")
        vehicle.sleep(ARM_RETRY_VEHICLE_S)
    vehicle.wait("the armed flag in HEARTBEAT", lambda: vehicle.armed, STATE_CHANGE_TIMEOUT_S)
    vehicle.step("armed")


def disarm(vehicle: Vehicle) -> None:
    """Disarm and wait for the armed flag to clear."""
    vehicle.step("disarming")
    result = send_arm_disarm(vehicle, arm=False)
    if result != MAV.MAV_RESULT_ACCEPTED:
        raise ScriptError(f"disarm refused: {result_name(result)}{vehicle.refusal_reason()}")
    wait_disarmed(vehicle, STATE_CHANGE_TIMEOUT_S)


def wait_disarmed(vehicle: Vehicle, timeout_s: float) -> None:
    vehicle.wait("the armed flag to clear", lambda: not vehicle.armed, timeout_s, lambda: f"mode {vehicle.mode_name}")
    vehicle.step("disarmed")


def wait_auto_disarm(vehicle: Vehicle) -> None:
    """After touchdown: the vehicle disarms itself (COM_DISARM_LAND)."""
    vehicle.step("waiting for the automatic disarm")
    wait_disarmed(vehicle, AUTO_DISARM_TIMEOUT_S)


def set_mode(vehicle: Vehicle, mode: str) -> None:
    """MAV_CMD_DO_SET_MODE with PX4's custom main/sub mode; wait until HEARTBEAT shows it."""
    if mode not in PX4_MODES:
        raise ScriptError(f"unknown mode {mode!r}; known: {', '.join(PX4_MODES)}")
    main_mode, sub_mode = PX4_MODES[mode]
    vehicle.step(f"switching to {mode}")
    result = vehicle.command_long(
        MAV.MAV_CMD_DO_SET_MODE,
        (
            MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,  # param1: base mode; custom-mode flag = use param2/3
            main_mode,  # param2: PX4 custom main mode (px4_custom_mode.h)
            sub_mode,  # param3: PX4 custom sub mode (AUTO sub modes), 0 otherwise
            0,  # param4: unused
            0,  # param5: unused
            0,  # param6: unused
            0,  # param7: unused
        ),
        f"mode {mode}",
    )
    if result != MAV.MAV_RESULT_ACCEPTED:
        raise ScriptError(f"mode {mode} refused: {result_name(result)}{vehicle.refusal_reason()}")
    vehicle.wait(f"HEARTBEAT to show mode {mode}", lambda: vehicle.mode_name == mode, STATE_CHANGE_TIMEOUT_S,
                 lambda: f"mode {vehicle.mode_name}")
    vehicle.step(f"mode is {mode}")


def wait_position_estimate(vehicle: Vehicle, timeout_s: float = 60.0) -> None:
    """Wait for GLOBAL_POSITION_INT, i.e. a global position estimate and a home altitude."""
    vehicle.wait("a position estimate (GLOBAL_POSITION_INT)", lambda: "GLOBAL_POSITION_INT" in vehicle.last, timeout_s)


def takeoff(vehicle: Vehicle, alt_m: float, tolerance_m: float = 0.5, timeout_s: float = 40.0) -> None:
    """MAV_CMD_NAV_TAKEOFF to alt_m above home; wait until within tolerance_m of it."""
    wait_position_estimate(vehicle)
    target_amsl_m = vehicle.home_amsl_m + alt_m
    vehicle.step(f"taking off to {alt_m:g} m above home ({target_amsl_m:.2f} m AMSL)")
    result = vehicle.command_long(
        MAV.MAV_CMD_NAV_TAKEOFF,
        (
            0,  # param1: minimum pitch, ignored by multicopters
            0,  # param2: unused
            0,  # param3: unused
            math.nan,  # param4: yaw, deg; NaN = keep the current heading
            math.nan,  # param5: latitude; NaN = take off where the vehicle is
            math.nan,  # param6: longitude; NaN = take off where the vehicle is
            target_amsl_m,  # param7: altitude, m above mean sea level (PX4 reads it as AMSL)
        ),
        "takeoff",
    )
    if result != MAV.MAV_RESULT_ACCEPTED:
        raise ScriptError(f"takeoff refused: {result_name(result)}{vehicle.refusal_reason()}")

    def near_target() -> bool:
        alt = vehicle.relative_alt_m
        return alt is not None and abs(alt - alt_m) <= tolerance_m

    vehicle.wait(f"altitude {alt_m:g} +/- {tolerance_m:g} m", near_target, timeout_s,
                 lambda: f"{_altitude_text(vehicle)}, mode {vehicle.mode_name}")
    vehicle.step(f"reached {_altitude_text(vehicle)}, mode {vehicle.mode_name}")


def land(vehicle: Vehicle) -> None:
    """MAV_CMD_NAV_LAND where the vehicle is."""
    vehicle.step("landing")
    result = vehicle.command_long(
        MAV.MAV_CMD_NAV_LAND,
        (
            0,  # param1: abort altitude, m; 0 = default
            0,  # param2: precision land mode; 0 = disabled
            0,  # param3: unused
            math.nan,  # param4: yaw, deg; NaN = keep the current heading
            math.nan,  # param5: latitude; NaN = land where the vehicle is
            math.nan,  # param6: longitude; NaN = land where the vehicle is
            0,  # param7: ground altitude, ignored when landing in place
        ),
        "land",
    )
    if result != MAV.MAV_RESULT_ACCEPTED:
        raise ScriptError(f"land refused: {result_name(result)}{vehicle.refusal_reason()}")


def wait_landed(vehicle: Vehicle, timeout_s: float) -> None:
    """Wait for EXTENDED_SYS_STATE landed_state ON_GROUND."""
    vehicle.wait("touchdown (landed state ON_GROUND)",
                 lambda: vehicle.landed_state == MAV.MAV_LANDED_STATE_ON_GROUND, timeout_s,
                 lambda: f"{_altitude_text(vehicle)}, mode {vehicle.mode_name}")
    vehicle.step(f"on the ground, {_altitude_text(vehicle)}")
