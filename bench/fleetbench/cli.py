"""Options and main(): start the stack, measure, read the exit step costs, report."""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

from contract.cli_support import positive_number
from fleet.stack import MAX_VEHICLES, Stack, StackConfig, StackError, StackPorts
from fleet.zenoh_router import free_tcp_endpoint

from . import __doc__ as PACKAGE_DOC
from .key_kinds import UNRECORDED_KEYS
from .measure import measure
from .report import report
from .step_costs import fleet_step_costs

PORT_OFFSET = 9300            # away from a default stack and from bench/demo_speed.py's 9000
EXIT_NOT_STARTED = 2          # a stack, recorder or monitor that does not start (bad options: 2 too)


def vehicle_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 1 <= value <= MAX_VEHICLES:
        raise argparse.ArgumentTypeError(f"{value} is outside 1..{MAX_VEHICLES}")
    return value


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=PACKAGE_DOC.splitlines()[0])
    parser.add_argument("--vehicles", type=vehicle_count, default=10)
    parser.add_argument("--speed", type=positive_number, default=1.0,
                        help="simulation speed (sim s per wall s, default %(default)g)")
    parser.add_argument("--duration", type=positive_number, default=60.0,
                        help="wall seconds recorded and monitored (default %(default)g)")
    parser.add_argument("--port-offset", type=int, default=PORT_OFFSET,
                        help="shift of every UDP port of the stack (default %(default)s)")
    parser.add_argument("--bridge-load", action="store_true",
                        help=f"also subscribe to {UNRECORDED_KEYS} in the bench and count it, as a `sitl bridge` "
                             "attached to every vehicle would (every MAVLink frame then crosses the router)")
    parser.add_argument("--keep", action="store_true",
                        help="keep the recording and the logs (their folder is printed)")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    workdir = Path(tempfile.mkdtemp(prefix="fleet-load-"))
    config = StackConfig(vehicles=args.vehicles, speed=args.speed, zenoh_listen=free_tcp_endpoint(),
                         ports=StackPorts.offset(args.port_offset), log_dir=workdir / "logs")
    print(f"fleet load: starting {args.vehicles} vehicles at --speed {args.speed:g} "
          f"(router {config.zenoh_endpoint}, port offset {args.port_offset}, files in {workdir})", flush=True)
    try:
        started_s = time.monotonic()
        with Stack(config, progress=lambda text: print(f"  stack: {text}", flush=True)) as stack:
            print(f"  stack ready in {time.monotonic() - started_s:.1f} s; measuring {args.duration:g} s", flush=True)
            run = measure(stack, args, workdir / "fleet.jsonl")
        run.step_costs = fleet_step_costs(stack.log_dir, config.instances)   # logged as they stopped
    except (StackError, RuntimeError) as exc:
        print(f"fleet load: error: {exc}", file=sys.stderr)
        return EXIT_NOT_STARTED
    finally:
        if not args.keep:
            shutil.rmtree(workdir, ignore_errors=True)
    return 0 if report(run, args) else 1
