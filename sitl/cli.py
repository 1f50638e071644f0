"""`python -m sitl`: the physics daemon's own command line, `run` and `airframes`.

Each subcommand is a module of `sitl.commands` defining `register(subparsers)`, which adds its
parser and sets `handler=` to a function taking the parsed arguments and returning the exit
status; COMMANDS lists them. The installed `sitl` command is the fleet's command line
(fleet/cli.py), which registers these two next to the fleet tools (`up`, `demo`, `monitor`,
`record`, `plot`, `bridge`, `fault`); the daemon cannot import the fleet, so `python -m sitl up` names
the command to run instead.

Exit status: 0 on success and on a clean stop (Ctrl-C, SIGTERM); 2 for a usage error or a bad
input the user can fix (unknown airframe, bad --home, port in use): one line on stderr, no
traceback; 1 when the simulation stopped on an internal error.
"""

from __future__ import annotations

import argparse
import sys

from contract.cli_support import EXIT_USAGE, run_main
from sitl.commands import airframes, run

COMMANDS = (airframes, run)
FLEET_COMMANDS = ("up", "demo", "monitor", "record", "plot", "bridge", "fault")   # fleet/cli.py's own
DESCRIPTION = ("Multirotor physics daemon speaking PX4's simulator (HIL) MAVLink protocol "
               "in lockstep, with ground truth over Zenoh.")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sitl", description=DESCRIPTION,
        epilog=f"The fleet commands ({', '.join(FLEET_COMMANDS)}) are `sitl COMMAND` (the "
               "installed command) or `python -m fleet COMMAND`.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        module.register(subparsers)
    return parser


def fleet_command_error(command: str) -> str:
    """The one stderr line for `python -m sitl COMMAND` when COMMAND is a fleet tool."""
    return (f"python -m sitl {command}: error: `{command}` is a fleet command, not the daemon's: "
            f"run `sitl {command}` or `python -m fleet {command}`")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in FLEET_COMMANDS:
        print(fleet_command_error(argv[0]), file=sys.stderr)
        return EXIT_USAGE
    return run_main("sitl", build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
