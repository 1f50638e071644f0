"""Arm, wait until armed, hold it armed a moment, disarm.

    python -m gcs_scripts.arm --url udpin:127.0.0.1:14550 [--hold 2]
"""

from __future__ import annotations

import argparse

from gcs_scripts import actions
from gcs_scripts.common import ScriptError, check_option_range, add_connection_arguments, connect, run_script


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("--hold", type=float, default=2.0, help="vehicle seconds to stay armed")
    args = parser.parse_args()
    check_option_range("hold", args.hold, 0.0, 60.0, "s", "PX4 auto-disarms on the ground after ~10 s")
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    if vehicle.armed:
        raise ScriptError("vehicle is already armed")
    actions.wait_position_estimate(vehicle)
    actions.arm(vehicle)
    vehicle.step(f"staying armed {args.hold:g} s")
    vehicle.sleep(args.hold)
    actions.disarm(vehicle)


if __name__ == "__main__":
    run_script(main)
