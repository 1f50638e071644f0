"""Command-line pieces `sitl` and `autopilot` share: argument types, logging, stop signals and
the main() that turns a CliError into one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading

LOG_LEVELS = ("debug", "info", "warning", "error")
LOG_FORMAT = "%(asctime)s.%(msecs)03d %(name)s %(levelname)s: %(message)s"
LOG_DATE_FORMAT = "%H:%M:%S"
EXIT_USAGE = 2
EXIT_INTERNAL_ERROR = 1
MAX_INSTANCE = 1000   # keeps every per-instance port (4560+i, 14540+i, 18570+i) valid, unprivileged


class CliError(Exception):
    """A problem the user can fix; run_main() prints it as one line and exits 2."""


def instance_number(text: str) -> int:
    """argparse type: an instance number within 0..MAX_INSTANCE."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= value <= MAX_INSTANCE:
        raise argparse.ArgumentTypeError(f"instance must be within 0..{MAX_INSTANCE}, got {value}")
    return value


def finite_number(text: str) -> float:
    """The finite float `text` spells; ValueError "expected a number, got 'x'" or "expected a
    finite number, got 'nan'" otherwise (callers put their own context before it)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"expected a finite number, got {text!r}")
    return value


def _finite_number(text: str) -> float:
    """argparse type: finite_number's value, its message as argparse's error."""
    try:
        return finite_number(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def positive_number(text: str) -> float:
    """argparse type: a finite number > 0 (seconds, a speed factor ...)."""
    value = _finite_number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def non_negative_number(text: str) -> float:
    """argparse type: a finite number >= 0 (a speed factor where 0 means unthrottled ...)."""
    value = _finite_number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def port_number(text: str) -> int:
    """argparse type: a UDP / TCP port within 1..65535."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 < value < 65536:
        raise argparse.ArgumentTypeError(f"port must be within 1..65535, got {value}")
    return value


def add_log_level_option(parser: argparse.ArgumentParser) -> None:
    """The --log-level option every subcommand that logs shares (default: info)."""
    parser.add_argument("--log-level", choices=LOG_LEVELS, default="info",
                        help="log verbosity on stderr (default: %(default)s)")


def configure_logging(level: str) -> None:
    """Log lines on stderr at `level` (one of LOG_LEVELS), with millisecond wall times."""
    logging.basicConfig(level=getattr(logging, level.upper()), format=LOG_FORMAT,
                        datefmt=LOG_DATE_FORMAT, stream=sys.stderr, force=True)


class StopRequest:
    """Set by SIGINT / SIGTERM once install() ran; loops poll is_set() in every bounded wait."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.signal_name = ""

    def install(self) -> None:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._on_signal)

    def _on_signal(self, signum, _frame) -> None:
        self.signal_name = signal.Signals(signum).name
        self._event.set()

    def is_set(self) -> bool:
        return self._event.is_set()


def run_main(prog: str, parser: argparse.ArgumentParser, argv: list[str] | None) -> int:
    """Parse argv, set up logging from --log-level and call the chosen subcommand's `handler`:
    its status, EXIT_USAGE with one stderr line for a CliError, 0 on KeyboardInterrupt."""
    args = parser.parse_args(argv)
    configure_logging(getattr(args, "log_level", "info"))
    try:
        return int(args.handler(args) or 0)
    except CliError as exc:
        print(f"{prog} {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 0
