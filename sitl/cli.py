"""`sitl`: the physics daemon's command line.

Subcommands live one per module in the `sitl.commands` package; each module defines
`register(subparsers)`, which adds its parser and sets `handler=` to a function taking the parsed
arguments and returning the exit status. `build_parser()` discovers every module of the package,
so adding a subcommand is adding a file (see sitl/commands/__init__.py).

Exit status: 0 on success and on a clean stop (Ctrl-C, SIGTERM); 2 for a usage error or a bad
input the user can fix (unknown airframe, bad --home, port in use): one line on stderr, no
traceback; 1 when the simulation stopped on an internal error.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import sitl.commands
from contract.cli_support import (EXIT_INTERNAL_ERROR, EXIT_USAGE, LOG_LEVELS, CliError,
                                        configure_logging, run_main)

__all__ = ["CliError", "EXIT_INTERNAL_ERROR", "EXIT_USAGE", "add_log_level_option",
           "build_parser", "command_modules", "configure_logging", "main"]


def add_log_level_option(parser: argparse.ArgumentParser) -> None:
    """The --log-level option every subcommand shares."""
    parser.add_argument("--log-level", choices=LOG_LEVELS, default="info",
                        help="log verbosity on stderr (default: info)")


def command_modules() -> list:
    """Every module of the sitl.commands package, in name order."""
    names = sorted(info.name for info in pkgutil.iter_modules(sitl.commands.__path__)
                   if not info.name.startswith("_"))
    return [importlib.import_module(f"sitl.commands.{name}") for name in names]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sitl",
        description="Multirotor physics daemon speaking PX4's simulator (HIL) MAVLink protocol "
                    "in lockstep, with ground truth over Zenoh.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in command_modules():
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    return run_main("sitl", build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
