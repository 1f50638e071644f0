"""`sitl up`: a Zenoh router and N simulator/autopilot pairs, until Ctrl-C or SIGTERM.

Prints one `ready: ...` line with the endpoints once every autopilot reports ready. A child
that stops early is reported with its last log lines, everything is stopped, exit 1.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from contract.busy_poll import ENV_VAR, add_busy_poll_option, flag_us
from contract.cli_support import CliError, add_log_level_option
from fleet.launcher import StopRequested, raise_on_stop_signals
from fleet.stack import POLL_S, READY_TIMEOUT_S, Stack, StackConfig, StackError, StackPorts
from fleet.zenoh_router import DEFAULT_LISTEN, ZenohError


def add_stack_arguments(parser, default_speed: float) -> None:
    """Options shared by `sitl up` and `sitl demo`."""
    parser.add_argument("--airframe", default="quad_x", help="airframe name or file (see `sitl airframes`)")
    parser.add_argument("--speed", type=float, default=default_speed,
                        help=f"simulation speed: 1 real time, k times real time, 0 as fast as possible "
                             f"(default {default_speed:g})")
    parser.add_argument("--seed", type=int, default=0, help="noise seed of instance 0 (instance i gets seed+i)")
    parser.add_argument("--zenoh-connect", metavar="ENDPOINT", default=None,
                        help="join this Zenoh router (zenohd or another stack's, e.g. tcp/127.0.0.1:7447) "
                             "instead of starting one; with --zenoh-listen too, start a router there "
                             "linked to this one")
    parser.add_argument("--port-offset", type=int, default=0,
                        help="shift every UDP port (HIL 4560+i, GCS 14550, API 14540+i, local 18570+i/14580+i) "
                             "by this much, to run two stacks side by side")
    parser.add_argument("--log-dir", type=Path, default=None, help="children's logs (default: a new temp dir)")
    parser.add_argument("--state-dir", type=Path, default=None,
                        help="autopilot parameter storage, params_instance<i>.json (default: DIR/state under --log-dir)")
    parser.add_argument("--ready-timeout", type=float, default=READY_TIMEOUT_S,
                        help="wall seconds to wait for every autopilot to be ready (default %(default)g)")
    parser.add_argument("--sim-arg", action="append", default=None, metavar="ARG",
                        help="extra argument for every `sitl run` (repeat; e.g. --sim-arg=--wind --sim-arg=5)")
    add_busy_poll_option(parser, f"{ENV_VAR} or each process's own; 0 when the vehicles need more "
                                 "cores than the machine allows, two each")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "up", help="run a whole stack: Zenoh router + N simulator/autopilot pairs",
        description="Start an embedded Zenoh router (or join one) and N sitl/autopilot pairs; print one "
                    "ready line with the endpoints; stop everything on Ctrl-C or SIGTERM.")
    add_log_level_option(parser)
    add_stack_arguments(parser, default_speed=1.0)
    parser.add_argument("--vehicles", type=int, default=1, help="number of vehicles (default 1)")
    parser.add_argument("--zenoh-listen", metavar="ENDPOINT", default=None,
                        help=f"where the embedded router listens (default {DEFAULT_LISTEN})")
    parser.add_argument("--first-instance", type=int, default=0,
                        help="number of the first vehicle (instances N.., system ids N+1..; default 0): "
                             "give each stack of a fleet its own range")
    parser.set_defaults(handler=run)


def stack_config(args, vehicles: int, zenoh_listen: str | None) -> StackConfig:
    return StackConfig(
        airframe=args.airframe,
        vehicles=vehicles,
        speed=args.speed,
        seed=args.seed,
        zenoh_connect=args.zenoh_connect,
        zenoh_listen=zenoh_listen,
        first_instance=getattr(args, "first_instance", 0),
        ports=StackPorts.offset(args.port_offset),
        sim_args=tuple(args.sim_arg or ()),
        state_dir=args.state_dir,
        log_dir=args.log_dir,
        ready_timeout_s=args.ready_timeout,
        busy_poll_us=flag_us(args),
    )


def progress(text: str) -> None:
    print(f"sitl up: {text}", flush=True)


def run(args) -> int:
    try:
        config = stack_config(args, args.vehicles, args.zenoh_listen)
        config.validate()
    except StackError as exc:
        raise CliError(str(exc)) from None
    restore_signals = raise_on_stop_signals()
    try:
        with Stack(config, progress=progress) as stack:
            print(stack.ready_line(), flush=True)
            while True:
                stack.raise_if_child_died()
                time.sleep(POLL_S)
    except StopRequested as stop:
        progress(f"{stop} received: stopped every process")
        return 0
    except ZenohError as exc:
        raise CliError(str(exc)) from None
    except StackError as exc:
        print(f"sitl up: error: {exc}", file=sys.stderr, flush=True)
        print("sitl up: stopped every process", file=sys.stderr, flush=True)
        return 1
    finally:
        restore_signals()
