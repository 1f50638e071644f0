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
import logging
import pkgutil
import sys

import sitl.commands

LOG_LEVELS = ("debug", "info", "warning", "error")
LOG_FORMAT = "%(asctime)s.%(msecs)03d %(name)s %(levelname)s: %(message)s"
LOG_DATE_FORMAT = "%H:%M:%S"
EXIT_USAGE = 2
EXIT_INTERNAL_ERROR = 1


class CliError(Exception):
    """A problem the user can fix; main() prints it as one line and exits 2."""


def add_log_level_option(parser: argparse.ArgumentParser) -> None:
    """The --log-level option every subcommand shares."""
    parser.add_argument("--log-level", choices=LOG_LEVELS, default="info",
                        help="log verbosity on stderr (default: info)")


def configure_logging(level: str) -> None:
    logging.basicConfig(level=getattr(logging, level.upper()), format=LOG_FORMAT,
                        datefmt=LOG_DATE_FORMAT, stream=sys.stderr, force=True)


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
    parser = build_parser()
    args = parser.parse_args(argv)
    configure_logging(getattr(args, "log_level", "info"))
    try:
        return int(args.handler(args) or 0)
    except CliError as exc:
        print(f"sitl {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
