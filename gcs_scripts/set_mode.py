"""Switch the flight mode (PX4 custom modes) and wait until the vehicle reports it.

    python -m gcs_scripts.set_mode --url udpin:127.0.0.1:14550 --mode POSCTL|HOLD|LAND|RTL|TAKEOFF
"""

from __future__ import annotations

import argparse

from gcs_scripts import actions
from gcs_scripts.common import PX4_MODES, add_connection_arguments, connect, run_script


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("--mode", required=True, type=str.upper, choices=sorted(PX4_MODES), help="mode name")
    args = parser.parse_args()
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    vehicle.step(f"current mode {vehicle.mode_name}")
    actions.set_mode(vehicle, args.mode)


if __name__ == "__main__":
    run_script(main)
