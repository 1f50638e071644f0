"""Inject a failure (MAV_CMD_INJECT_FAILURE), as MAVSDK's failure plugin and PX4's `failure` command do.

    python -m gcs_scripts.inject_failure --url udpin:127.0.0.1:14550 gps off
    python -m gcs_scripts.inject_failure --url udpin:127.0.0.1:14550 motor off --instance 2
    python -m gcs_scripts.inject_failure --url udpin:127.0.0.1:14550 gps ok

SYS_FAILURE_EN must be 1 on the vehicle (`--enable` sets it first). The vehicle answers as PX4
does: ACCEPTED, DENIED (injection disabled, bad parameters) or UNSUPPORTED (a unit or type it
does not inject); the script exits 1 unless ACCEPTED, printing the vehicle's reason.
"""

from __future__ import annotations

import argparse

from gcs_scripts.common import MAV, ScriptError, add_connection_arguments, connect, result_name, run_script
from gcs_scripts.param import write_param

# PX4's `failure` command names (src/systemcmds/failure/failure.cpp) -> MAVLink FAILURE_UNIT / FAILURE_TYPE
UNITS = {
    "gyro": MAV.FAILURE_UNIT_SENSOR_GYRO, "accel": MAV.FAILURE_UNIT_SENSOR_ACCEL, "mag": MAV.FAILURE_UNIT_SENSOR_MAG,
    "baro": MAV.FAILURE_UNIT_SENSOR_BARO, "gps": MAV.FAILURE_UNIT_SENSOR_GPS,
    "optical_flow": MAV.FAILURE_UNIT_SENSOR_OPTICAL_FLOW, "vio": MAV.FAILURE_UNIT_SENSOR_VIO,
    "distance_sensor": MAV.FAILURE_UNIT_SENSOR_DISTANCE_SENSOR, "airspeed": MAV.FAILURE_UNIT_SENSOR_AIRSPEED,
    "battery": MAV.FAILURE_UNIT_SYSTEM_BATTERY, "motor": MAV.FAILURE_UNIT_SYSTEM_MOTOR,
    "servo": MAV.FAILURE_UNIT_SYSTEM_SERVO, "avoidance": MAV.FAILURE_UNIT_SYSTEM_AVOIDANCE,
    "rc_signal": MAV.FAILURE_UNIT_SYSTEM_RC_SIGNAL, "mavlink_signal": MAV.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL,
}
TYPES = {
    "ok": MAV.FAILURE_TYPE_OK, "off": MAV.FAILURE_TYPE_OFF, "stuck": MAV.FAILURE_TYPE_STUCK,
    "garbage": MAV.FAILURE_TYPE_GARBAGE, "wrong": MAV.FAILURE_TYPE_WRONG, "slow": MAV.FAILURE_TYPE_SLOW,
    "delayed": MAV.FAILURE_TYPE_DELAYED, "intermittent": MAV.FAILURE_TYPE_INTERMITTENT,
}
MAX_INSTANCE = 255


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("unit", choices=sorted(UNITS), help="the failing unit (PX4's failure command names)")
    parser.add_argument("type", choices=sorted(TYPES), help="the failure type; ok ends it")
    parser.add_argument("--instance", type=int, default=0, help="1..N one instance, 0 all (default 0)")
    parser.add_argument("--enable", action="store_true", help="set SYS_FAILURE_EN 1 first")
    args = parser.parse_args()
    if not 0 <= args.instance <= MAX_INSTANCE:
        raise ScriptError(f"--instance {args.instance} must be 0..{MAX_INSTANCE}")
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    if args.enable:
        write_param(vehicle, "SYS_FAILURE_EN", "1")
    what = f"{args.unit} {args.type}" + (f" (instance {args.instance})" if args.instance else "")
    vehicle.step(f"injecting {what}")
    params = (float(UNITS[args.unit]), float(TYPES[args.type]), float(args.instance), 0.0, 0.0, 0.0, 0.0)
    result = vehicle.command_long(MAV.MAV_CMD_INJECT_FAILURE, params, f"the {what} failure")
    if result != MAV.MAV_RESULT_ACCEPTED:
        raise ScriptError(f"the vehicle answered {result_name(result)} to {what}{vehicle.refusal_reason()}")
    print(f"{what}: ACCEPTED", flush=True)


if __name__ == "__main__":
    run_script(main)
