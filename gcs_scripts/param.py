"""Read or write one parameter.

    python -m gcs_scripts.param --url udpin:127.0.0.1:14550 get MPC_XY_VEL_MAX
    python -m gcs_scripts.param --url udpin:127.0.0.1:14550 set MPC_XY_VEL_MAX 8

INT32 values travel bytewise in the float field of PARAM_VALUE / PARAM_SET, as PX4 does.
"""

from __future__ import annotations

import argparse
import math

from contract.cli_support import finite_number
from gcs_scripts.common import (
    MAV,
    ScriptError,
    Vehicle,
    add_connection_arguments,
    connect,
    int32_as_param_float,
    param_float_as_int32,
    run_script,
)

PARAM_ID_MAX_CHARS = 16  # PARAM_VALUE.param_id is char[16] (common.xml)
PARAM_TIMEOUT_S = 5.0  # vehicle seconds for the PARAM_VALUE answer
INTEGER_TYPES = frozenset({
    MAV.MAV_PARAM_TYPE_UINT8, MAV.MAV_PARAM_TYPE_INT8, MAV.MAV_PARAM_TYPE_UINT16,
    MAV.MAV_PARAM_TYPE_INT16, MAV.MAV_PARAM_TYPE_UINT32, MAV.MAV_PARAM_TYPE_INT32,
})


def param_id_text(msg) -> str:
    """PARAM_VALUE.param_id as text (pymavlink may hand back bytes or a NUL-padded str)."""
    pid = msg.param_id
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", errors="replace")
    return pid.rstrip("\x00")


def decoded_value(msg) -> float | int:
    """PARAM_VALUE's value in its own type."""
    if msg.param_type in INTEGER_TYPES:
        return param_float_as_int32(msg.param_value)
    return msg.param_value


def read_param(vehicle: Vehicle, name: str):
    """PARAM_REQUEST_READ by name; return the PARAM_VALUE answer."""
    vehicle.param_values.clear()
    # param_index -1 = look the parameter up by param_id (common.xml PARAM_REQUEST_READ).
    vehicle.conn.mav.param_request_read_send(vehicle.sysid, vehicle.compid, name.encode("ascii"), -1)

    def answer():
        return next((m for m in vehicle.param_values if param_id_text(m) == name), None)

    return vehicle.wait(f"PARAM_VALUE for {name}", answer, PARAM_TIMEOUT_S,
                        lambda: "no such parameter on the vehicle?")


def write_param(vehicle: Vehicle, name: str, text_value: str):
    """PARAM_SET with the parameter's own type (learned by reading it first); return the echo."""
    current = read_param(vehicle, name)
    param_type = current.param_type
    if param_type in INTEGER_TYPES:
        try:
            value = int(text_value, 0)
        except ValueError:
            raise ScriptError(f"{name} is an integer parameter; {text_value!r} is not an integer") from None
        wire_value = int32_as_param_float(value)
    else:
        try:
            value = finite_number(text_value)
        except ValueError as exc:
            raise ScriptError(f"{name} is a float parameter; {exc}") from None
        wire_value = value
    vehicle.step(f"setting {name} = {value} (was {decoded_value(current)})")
    vehicle.param_values.clear()
    vehicle.conn.mav.param_set_send(vehicle.sysid, vehicle.compid, name.encode("ascii"), wire_value, param_type)

    def echo():
        return next((m for m in vehicle.param_values if param_id_text(m) == name), None)

    answer = vehicle.wait(f"the PARAM_VALUE echo of {name}", echo, PARAM_TIMEOUT_S)
    stored = decoded_value(answer)
    if param_type in INTEGER_TYPES:
        kept = stored == value
    else:
        kept = math.isclose(stored, value, rel_tol=1e-6, abs_tol=1e-6)  # float32 on the wire
    if not kept:
        raise ScriptError(f"vehicle kept {name} = {stored} instead of {value} (out of range?)")
    return answer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    sub = parser.add_subparsers(dest="action", required=True)
    get = sub.add_parser("get", help="print one parameter")
    get.add_argument("name")
    put = sub.add_parser("set", help="set one parameter and check the echo")
    put.add_argument("name")
    put.add_argument("value")
    args = parser.parse_args()
    name = args.name.upper()
    if not name.isascii() or not 0 < len(name) <= PARAM_ID_MAX_CHARS:
        raise ScriptError(f"parameter name {args.name!r} must be 1..{PARAM_ID_MAX_CHARS} ASCII characters")
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    if args.action == "get":
        msg = read_param(vehicle, name)
    else:
        msg = write_param(vehicle, name, args.value)
    print(f"{name} = {decoded_value(msg)}", flush=True)


if __name__ == "__main__":
    run_script(main)
