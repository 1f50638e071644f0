"""How long each end of the lockstep HIL link busy-polls for the other's message before it blocks.

Busy polling cuts a loopback round trip from ~85 us (a blocking wake-up) to a few us. It pays
while the simulator and the autopilot each have a core of their own: `sitl demo` alone on a
2-core machine flew at 5.8x real time with it and 3.4x without. When more lockstep processes
run than there are cores (a fleet: `sitl up --vehicles 10` on 2 cores), each spinning process
takes the core another one is waiting for (docs/benchmarks.md "Busy polling in a fleet").

The window of a process: `--busy-poll-us` on `sitl run` / `autopilot run`; else the environment
variable MAVSITL_BUSY_POLL_US (inherited by every process started from that environment); else
the built-in default of that end. `sitl up` gives its children 0 when its vehicles need more
cores than the machine allows it (two per vehicle), unless its own flag or the variable says.
"""
from __future__ import annotations

import argparse
import math
import os
from typing import Mapping

from contract.cli_support import CliError

ENV_VAR = "MAVSITL_BUSY_POLL_US"
SIM_DEFAULT_US = 150.0        # the simulator's window (a UDP round trip ~6 us polled, ~85 us blocking)
AUTOPILOT_DEFAULT_US = 200.0  # the autopilot's: the simulator's step runs while it polls
MAX_US = 10_000.0             # beyond a sensor period (4000 us of sim time) spinning buys nothing


def parse_busy_poll_us(text: str) -> float:
    """A window in microseconds, 0..MAX_US; ValueError otherwise."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= MAX_US):
        raise ValueError(f"expected microseconds 0..{MAX_US:g}, got {text!r}")
    return value


def from_environment(environ: Mapping[str, str] = os.environ) -> float | None:
    """MAVSITL_BUSY_POLL_US when set (ValueError if it is not a window), else None."""
    text = environ.get(ENV_VAR)
    if text is None or not text.strip():
        return None
    try:
        return parse_busy_poll_us(text)
    except ValueError as exc:
        raise ValueError(f"{ENV_VAR}: {exc}") from None


def busy_poll_s(flag_us: float | None, default_us: float, environ: Mapping[str, str] = os.environ) -> float:
    """The window in seconds: the flag, else the environment, else the default."""
    if flag_us is not None:
        return flag_us * 1e-6
    env_us = from_environment(environ)
    return (default_us if env_us is None else env_us) * 1e-6


def cores_allowed() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def stack_children_busy_poll_us(flag_us: float | None, vehicles: int,
                                environ: Mapping[str, str] = os.environ, cores: int | None = None) -> float | None:
    """What `sitl up` passes its children: the flag; None (their own choice) when the environment
    sets it or the machine has two cores per vehicle; else 0."""
    if flag_us is not None:
        return flag_us
    if from_environment(environ) is not None:
        return None
    return None if 2 * vehicles <= (cores_allowed() if cores is None else cores) else 0.0


def add_busy_poll_option(parser: argparse.ArgumentParser, default_text: str) -> None:
    """--busy-poll-us on a `run` or `up` command (read it with flag_us(args): None when not
    given); default_text tells the default in the help."""
    parser.add_argument("--busy-poll-us", type=_busy_poll_argument, default=argparse.SUPPRESS, metavar="US",
                        help=f"wall us of busy polling for the lockstep peer before blocking "
                             f"(0..{MAX_US:g}; default {default_text})")


def flag_us(args: argparse.Namespace) -> float | None:
    """The --busy-poll-us given on the command line, None when it was not."""
    return getattr(args, "busy_poll_us", None)


def _busy_poll_argument(text: str) -> float:
    try:
        return parse_busy_poll_us(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def busy_poll_s_for_cli(flag_us: float | None, default_us: float) -> float:
    """busy_poll_s with a bad MAVSITL_BUSY_POLL_US as a CliError (one line, exit 2)."""
    try:
        return busy_poll_s(flag_us, default_us)
    except ValueError as exc:
        raise CliError(str(exc)) from None
