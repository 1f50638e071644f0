"""`sitl monitor`: a live terminal view of every vehicle on the Zenoh network (docs/monitor.md)."""

from __future__ import annotations

import json
import math
import sys
import time

from contract.cli_support import StopRequest, add_log_level_option, positive_number
from fleet.zenoh_router import add_router_option

DEFAULT_REFRESH_S = 0.25  # wall s between screen redraws
DEFAULT_WAIT_S = 3.0      # wall s --once collects samples for
STARTUP_OPEN_S = 5.0      # wall s the live view waits for the router before saying so
STOP_POLL_S = 0.05        # wall s between checks for Ctrl-C / SIGTERM while waiting


def register(subparsers) -> None:
    from fleet.monitor.model import STALE_AFTER_S

    parser = subparsers.add_parser(
        "monitor", help="live view of every vehicle on the Zenoh network",
        description="Subscribe to sitl/*/* and autopilot/*/* through a Zenoh router and show, per "
                    "vehicle, mode, armed, position, altitude, ground speed, battery, message rates "
                    "and link ages. Bad payloads are counted, never fatal.")
    add_log_level_option(parser)
    add_router_option(parser)
    parser.add_argument("--refresh", type=positive_number, default=DEFAULT_REFRESH_S, metavar="S",
                        help="wall seconds between redraws (default %(default)g)")
    parser.add_argument("--once", action="store_true",
                        help="collect for --wait seconds, print one snapshot and exit")
    parser.add_argument("--json", action="store_true",
                        help="print JSON snapshots (one line each) instead of the table")
    parser.add_argument("--wait", type=positive_number, default=DEFAULT_WAIT_S, metavar="S",
                        help="with --once: wall seconds to collect samples for (default %(default)g)")
    parser.add_argument("--stale", type=positive_number, default=STALE_AFTER_S, metavar="S",
                        help="a source with no sample for this many wall seconds is stale "
                             "(default %(default)g)")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from fleet.monitor.live import LiveFleet
    from fleet.zenoh_router import join_router

    start_s = time.monotonic()
    open_deadline_s = start_s + (args.wait if args.once else STARTUP_OPEN_S)
    session = join_router(args.zenoh_connect, open_deadline_s, progress=lambda waited_s: print(
        f"sitl monitor: waiting for the router at {args.zenoh_connect} ({waited_s:.0f} s; is `sitl up` "
        "running?)", file=sys.stderr, flush=True))
    stop = StopRequest()
    stop.install()
    with LiveFleet(session) as fleet:
        if args.once:
            sleep_until(start_s + args.wait, stop)
            print_snapshot(fleet.snapshot(args.stale), args)
            return 0
        while not stop.is_set():
            print_snapshot(fleet.snapshot(args.stale), args, clear=not args.json)
            sleep_until(time.monotonic() + args.refresh, stop)
    return 0


def sleep_until(deadline_s: float, stop) -> None:
    """Sleep until the monotonic deadline, waking early on Ctrl-C / SIGTERM."""
    while not stop.is_set():
        left_s = deadline_s - time.monotonic()
        if left_s <= 0:
            return
        time.sleep(min(left_s, STOP_POLL_S))


def finite_or_null(value):
    """value with every non-finite float replaced by None, so the JSON stays standard."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite_or_null(v) for v in value]
    return value


def print_snapshot(snapshot: dict, args, clear: bool = False) -> None:
    from fleet.monitor.render import CLEAR_HOME, render

    if args.json:
        text = json.dumps(finite_or_null(snapshot), allow_nan=False)
    else:
        title = f"sitl monitor  {args.zenoh_connect}  {time.strftime('%H:%M:%S')}"
        text = (CLEAR_HOME if clear else "") + render(snapshot, title)
    sys.stdout.write(text + "\n")
    sys.stdout.flush()
