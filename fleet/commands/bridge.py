"""`sitl bridge`: a local UDP MAVLink endpoint for the vehicles on a Zenoh network (fleet/bridge.py)."""

from __future__ import annotations

import json
import time

from contract.cli_support import CliError, StopRequest, add_log_level_option, instance_number
from contract.ports import GCS_REMOTE_PORT, LOOPBACK_HOST
from fleet.zenoh_router import add_router_option

STARTUP_OPEN_S = 30.0      # wall s to wait for the router at start
PROGRESS_PERIOD_S = 10.0   # wall s between two status lines
NO_VEHICLE_HINT_S = 5.0    # wall s without any vehicle frame before saying what to check


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "bridge", help="give a ground station a local UDP endpoint for vehicles on the Zenoh network",
        description="Forward every vehicle's MAVLink from mavlink/{i}/out to a UDP ground station and "
                    "the ground station's frames to mavlink/{i}/in (by target system; broadcasts to all).")
    add_log_level_option(parser)
    add_router_option(parser)
    parser.add_argument("--udp", metavar="HOST:PORT", default=f"{LOOPBACK_HOST}:{GCS_REMOTE_PORT}",
                        help="where the ground station listens (default %(default)s, QGroundControl's port)")
    parser.add_argument("--bind", metavar="HOST:PORT", default="127.0.0.1:0",
                        help="the bridge's own UDP address (default: loopback, a free port; printed)")
    parser.add_argument("--instance", type=instance_number, action="append", default=None,
                        help="bridge only this vehicle instance (repeat; default: every vehicle)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall seconds (default: until Ctrl-C / SIGTERM)")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from fleet.bridge import MavlinkBridge, parse_address
    from fleet.zenoh_router import ZenohError, join_router, parse_tcp_endpoint

    try:
        parse_tcp_endpoint(args.zenoh_connect)
        gcs, bind = parse_address(args.udp), parse_address(args.bind)
    except (ZenohError, ValueError) as exc:
        raise CliError(str(exc)) from None
    if args.duration is not None and not args.duration > 0:
        raise CliError(f"--duration must be > 0 seconds, got {args.duration}")
    print(f"sitl bridge: joining the Zenoh router at {args.zenoh_connect} ...", flush=True)
    session = join_router(args.zenoh_connect, time.monotonic() + STARTUP_OPEN_S, progress=lambda waited_s: print(
        f"sitl bridge: still waiting for the router at {args.zenoh_connect} ({waited_s:.0f} of "
        f"{STARTUP_OPEN_S:.0f} s)", flush=True))
    try:
        bridge = MavlinkBridge(session, gcs, bind, tuple(args.instance or ()))
    except OSError as exc:
        session.close()
        raise CliError(f"--bind {args.bind}: {exc}") from None
    host, port = bridge.local_address
    print(f"sitl bridge: ready: UDP {host}:{port} <-> ground station {gcs[0]}:{gcs[1]}; "
          f"vehicles: {', '.join(map(str, args.instance)) if args.instance else 'all'}", flush=True)
    stop = StopRequest()
    stop.install()
    try:
        _serve(bridge, args, stop)
    finally:
        bridge.close()
        session.close()
    print(f"sitl bridge: stopped; {json.dumps(bridge.counters.as_dict())}", flush=True)
    return 0


def _serve(bridge, args, stop) -> None:
    start_s = time.monotonic()
    end_s = None if args.duration is None else start_s + args.duration
    next_progress_s = start_s + PROGRESS_PERIOD_S
    hinted = False
    while not stop.is_set() and (end_s is None or time.monotonic() < end_s):
        bridge.serve_once()
        now_s = time.monotonic()
        counters = bridge.counters
        if not hinted and not counters.vehicles and now_s - start_s > NO_VEHICLE_HINT_S:
            hinted = True
            print(f"sitl bridge: no vehicle frames after {NO_VEHICLE_HINT_S:g} s: check that the autopilots "
                  f"join {args.zenoh_connect} and run without --no-zenoh-mavlink", flush=True)
        if now_s >= next_progress_s:
            next_progress_s = now_s + PROGRESS_PERIOD_S
            print(f"sitl bridge: {len(counters.vehicles)} vehicles, {counters.to_gcs_frames} frames to the ground "
                  f"station, {counters.to_vehicle_frames} to vehicles, {counters.unknown_target} for unknown "
                  f"systems, {counters.bad_datagrams} bad datagrams", flush=True)
