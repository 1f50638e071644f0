"""`sitl demo`: start a one-vehicle stack, fly arm -> takeoff -> hover -> land, print the errors.

With --mission it flies a small survey in AUTO.MISSION instead (fleet/demo_mission.py: upload,
takeoff, three 30 m passes at 5 m/s, land) and prints the path figures (cross-track error,
overshoot at the corners, time), checked against the mission bounds of fleet/path_metrics.py.

The flight goes through the MAVLink GCS port with pymavlink (gcs_scripts.takeoff_hover_land),
measured against the simulator's ground truth over the stack's own embedded Zenoh router (on a
free loopback port, so no external Zenoh is needed and a running `sitl up` is not disturbed).

Default speed 0 (as fast as the machine allows): the demo is a check that everything works, so
it should finish in seconds, not in the minute a real-time flight takes; `--speed 1` shows it in
real time (e.g. to watch it in QGroundControl). Exit 0 when the flight completed, disarmed, and
every figure is within the project's calm-air bounds; 1 otherwise, with the reason.
"""

from __future__ import annotations

import argparse
import socket
import sys
import time

from contract.cli_support import CliError, add_log_level_option
from fleet.commands.up import add_stack_arguments, stack_config
from fleet.flight_metrics import CALM_AIR_BOUNDS, bound_failures
from fleet.launcher import StopRequested, raise_on_stop_signals
from fleet.stack import Stack, StackError
from fleet.zenoh_router import ZenohError, free_tcp_endpoint
from gcs_scripts.common import ScriptError

DEFAULT_SPEED = 0.0  # as fast as possible: see the module docstring


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo", help="fly a measured takeoff / hover / land on a fresh one-vehicle stack",
        description=__doc__.split("\n\n")[0].removeprefix("`sitl demo`: "))
    add_log_level_option(parser)
    add_stack_arguments(parser, default_speed=DEFAULT_SPEED)
    parser.add_argument("--alt", type=float, default=10.0, help="takeoff altitude above home, m (default 10)")
    parser.add_argument("--hover", type=float, default=10.0, help="hover duration, vehicle seconds (default 10)")
    parser.add_argument("--mission", action="store_true",
                        help="fly a small survey mission (AUTO.MISSION) instead of takeoff / hover / land")
    parser.add_argument("--check", action=argparse.BooleanOptionalAction, default=True,
                        help="fail (exit 1) when a figure is outside the calm-air bounds (default: check)")
    parser.set_defaults(handler=run)


def check_udp_port_free(port: int) -> str | None:
    """None if 127.0.0.1:port can be bound now, else why not."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(("127.0.0.1", port))
        except OSError as exc:
            return exc.strerror or str(exc)
    return None


def progress(text: str) -> None:
    print(f"sitl demo: {text}", flush=True)


def report_mission(result, args, wall_start_s: float) -> int:
    from fleet.path_metrics import path_bound_failures

    print(f"demo mission ({args.airframe}, --speed {args.speed:g}): a survey of three 30 m passes at 5 m/s, "
          "10 m up, then land", flush=True)
    for line in result.summary_lines():
        print(f"  {line}", flush=True)
    print(f"  total wall time: {time.monotonic() - wall_start_s:.1f} s", flush=True)
    failures = path_bound_failures(result.metrics) if args.check else []
    if failures:
        print("sitl demo: FAILED: " + "; ".join(failures), file=sys.stderr, flush=True)
        return 1
    print("sitl demo: OK", flush=True)
    return 0


def run(args) -> int:
    from fleet.demo_flight import fly_measured
    from fleet.demo_mission import fly_mission_measured
    from fleet.path_metrics import PathMetricsError

    if not 1.0 <= args.alt <= 100.0:
        raise CliError(f"--alt {args.alt:g} m is outside 1..100 m")
    if not 0.0 <= args.hover <= 600.0:
        raise CliError(f"--hover {args.hover:g} s is outside 0..600 s")
    try:
        config = stack_config(args, vehicles=1, zenoh_listen=free_tcp_endpoint())
        config.validate()
    except StackError as exc:
        raise CliError(str(exc)) from None
    busy = check_udp_port_free(config.ports.gcs)
    if busy:
        raise CliError(f"UDP port 127.0.0.1:{config.ports.gcs} (the GCS port the demo listens on) is taken: {busy}; "
                       "close QGroundControl or the other stack, or use --port-offset")
    wall_start_s = time.monotonic()
    restore_signals = raise_on_stop_signals()
    try:
        with Stack(config, progress=progress) as stack:
            progress(f"{stack.ready_line()}; startup took {time.monotonic() - wall_start_s:.1f} s")
            if args.mission:
                return report_mission(fly_mission_measured(stack), args, wall_start_s)
            result = fly_measured(stack, args.alt, args.hover)
    except StopRequested as stop:
        progress(f"{stop} received: stopped")
        return 1
    except ZenohError as exc:
        raise CliError(str(exc)) from None
    except (StackError, ScriptError, PathMetricsError) as exc:
        print(f"sitl demo: FAILED: {exc}", file=sys.stderr, flush=True)
        return 1
    finally:
        restore_signals()
    print(f"demo flight ({args.airframe}, --speed {args.speed:g}): arm, take off to {args.alt:g} m, "
          f"hover {args.hover:g} s, land", flush=True)
    for line in result.summary_lines():
        print(f"  {line}", flush=True)
    print(f"  total wall time: {time.monotonic() - wall_start_s:.1f} s", flush=True)
    failures = [] if not args.check else bound_failures(result.metrics, CALM_AIR_BOUNDS)
    if not result.disarmed:
        failures.append("the vehicle did not disarm after landing")
    if failures:
        print("sitl demo: FAILED: " + "; ".join(failures), file=sys.stderr, flush=True)
        return 1
    print("sitl demo: OK", flush=True)
    return 0
