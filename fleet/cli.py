"""`sitl`: the installed command line, the physics daemon's subcommands and the fleet tools.

`run` and `airframes` are registered from the daemon's own modules (sitl/commands/), `up`,
`demo`, `monitor`, `record`, `plot`, `bridge` and `fault` from fleet/commands/; each module defines
`register(subparsers)`, which adds its parser and sets `handler=` to a function taking the
parsed arguments and returning the exit status. COMMANDS lists them, in name order.
`python -m fleet ...` is the same command.

Exit status: 0 on success and on a clean stop (Ctrl-C, SIGTERM); 2 for a usage error or a bad
input the user can fix (unknown airframe, bad --home, port in use): one line on stderr, no
traceback; 1 when the simulation stopped on an internal error.
"""

from __future__ import annotations

import argparse
import sys

from contract.cli_support import run_main
from fleet.commands import bridge, demo, fault, monitor, plot, record, up
from sitl.cli import DESCRIPTION
from sitl.commands import airframes, run

COMMANDS = (airframes, bridge, demo, fault, monitor, plot, record, run, up)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sitl", description=DESCRIPTION)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    return run_main("sitl", build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
