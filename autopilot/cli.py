"""`autopilot`: the flight stack's command line (`autopilot run`).

Exit status: 0 on a clean stop (Ctrl-C, SIGTERM); 2 for a usage error or a bad input the user
can fix (unknown airframe, bad --hil address, port in use): one line on stderr, no traceback;
1 when the loop stopped on an internal error.
"""
from __future__ import annotations

import argparse
import logging
import math
import sys
from pathlib import Path

from contract.busy_poll import AUTOPILOT_DEFAULT_US, ENV_VAR, add_busy_poll_option, busy_poll_s_for_cli, flag_us
from contract.cli_support import (EXIT_INTERNAL_ERROR, CliError, StopRequest, add_log_level_option,
                                  instance_number, port_number, run_main)
from contract.ports import GCS_REMOTE_PORT, LOOPBACK_HOST, hil_port

log = logging.getLogger("autopilot.run")



def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite number of seconds > 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="autopilot",
        description="A small PX4-compatible multirotor flight stack that flies a simulator over "
                    "PX4's HIL protocol in lockstep and looks like PX4 to ground stations.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    run = sub.add_parser(
        "run", help="run one autopilot instance",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        description="Fly one vehicle: HIL link toward the simulator (HEARTBEAT first, then one "
                    "HIL_ACTUATOR_CONTROLS per HIL_SENSOR, lockstep), MAVLink GCS and API links as "
                    "PX4 SITL (14550 and 14540+i), status and estimate over Zenoh. Stop with Ctrl-C "
                    "or SIGTERM. Behaviour: docs/commander.md.")
    run.add_argument("--airframe", default="quad_x", help="airframe name or path to a .toml file")
    run.add_argument("--instance", type=instance_number, default=0,
                     help="instance i: MAVLink system id 1+i, HIL port 4560+i, API port 14540+i")
    run.add_argument("--hil", default=None, metavar="udp:HOST:PORT|tcp:HOST:PORT",
                     help="the simulator (default udp:127.0.0.1:4560+i); tcp connects as a client, "
                          "as PX4 does toward jMAVSim and Gazebo")
    run.add_argument("--gcs-remote-port", type=port_number, default=GCS_REMOTE_PORT, help="GCS link: send to this port")
    run.add_argument("--gcs-bind-port", type=port_number, default=None, help="GCS link: local port (default 18570+i)")
    run.add_argument("--api-remote-port", type=port_number, default=None, help="API link: send to this port (default 14540+i)")
    run.add_argument("--api-bind-port", type=port_number, default=None, help="API link: local port (default 14580+i)")
    run.add_argument("--mavlink-remote-host", default="127.0.0.1", help="host the GCS and API links send to")
    run.add_argument("--mavlink-bind-host", default="127.0.0.1", help="address the GCS and API links bind")
    run.add_argument("--state-dir", type=Path, default=None,
                     help="directory for persisted parameters (params_instanceI.json); default: none kept")
    run.add_argument("--tlog-dir", type=Path, default=None, metavar="DIR",
                     help="write a .tlog of each MAVLink link (gcs, api, zenoh) per run into DIR "
                          "(autopilot<i>-<link>-<UTC time>.tlog; mavlogdump.py, MAVExplorer, `sitl plot` read it)")
    run.add_argument("--use-ground-truth", action="store_true",
                     help="ask the simulator for HIL_STATE_QUATERNION and fly on it instead of the estimator "
                          "(then no HIL_GPS, magnetometer or barometer is needed)")
    run.add_argument("--hil-timeout", type=_positive_seconds, default=1.0, metavar="S",
                     help="wall seconds without HIL_SENSOR after which the HIL link counts as lost")
    run.add_argument("--zenoh-connect", default=None, metavar="ENDPOINT",
                     help="Zenoh endpoint to join, e.g. tcp/127.0.0.1:7447 (without it: a "
                          "loopback-only peer with multicast scouting off)")
    run.add_argument("--no-zenoh", action="store_true", help="publish nothing over Zenoh")
    add_busy_poll_option(run, f"{ENV_VAR} or {AUTOPILOT_DEFAULT_US:g}")
    run.add_argument("--no-zenoh-mavlink", action="store_true",
                     help="no MAVLink link over Zenoh (mavlink/{i}/out and mavlink/{i}/in); telemetry stays")
    run.add_argument("--stats", type=float, default=0.0, metavar="S", nargs="?", const=5.0,
                     help="log the loop cost every S wall seconds (always printed on exit)")
    add_log_level_option(run)
    run.set_defaults(handler=cmd_run)
    return parser


def build_app(args, should_stop=lambda: False):
    """AutopilotApp from the parsed arguments; CliError for anything the user can fix."""
    from autopilot.airframe import AirframeConfigError
    from autopilot.app import AutopilotApp
    from autopilot.hil.link import HilAddressError, parse_hil_address
    from autopilot.mavlink.endpoints import EndpointError, default_endpoints
    from autopilot.mavlink.tlog import TlogError
    from autopilot.wiring import AppConfig

    hil_text = args.hil or f"udp:{LOOPBACK_HOST}:{hil_port(args.instance)}"
    try:
        hil = parse_hil_address(hil_text)
    except HilAddressError as exc:
        raise CliError(f"--hil: {exc}") from None
    try:
        endpoints = default_endpoints(
            args.instance, bind_host=args.mavlink_bind_host, gcs_bind_port=args.gcs_bind_port,
            gcs_remote_port=args.gcs_remote_port, api_bind_port=args.api_bind_port,
            api_remote_port=args.api_remote_port, remote_host=args.mavlink_remote_host)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.stats is not None and not (math.isfinite(args.stats) and args.stats >= 0):
        raise CliError(f"--stats: expected seconds >= 0, got {args.stats}")
    config = AppConfig(
        airframe=args.airframe, instance=args.instance, hil=hil, endpoints=tuple(endpoints),
        state_dir=args.state_dir, use_ground_truth=args.use_ground_truth, zenoh=not args.no_zenoh,
        zenoh_mavlink=not args.no_zenoh_mavlink, zenoh_connect=args.zenoh_connect, tlog_dir=args.tlog_dir, hil_timeout_s=args.hil_timeout, stats_period_s=args.stats or 0.0,
        hil_busy_poll_s=busy_poll_s_for_cli(flag_us(args), AUTOPILOT_DEFAULT_US))
    try:
        return AutopilotApp(config, should_stop=should_stop)
    except AirframeConfigError as exc:
        raise CliError(f"--airframe {args.airframe}: {exc}") from None
    except (EndpointError, HilAddressError) as exc:
        raise CliError(str(exc)) from None
    except TlogError as exc:
        raise CliError(f"--tlog-dir: {exc}") from None
    except RuntimeError as exc:      # e.g. --use-ground-truth without a ground-truth input
        raise CliError(str(exc)) from None


def cmd_run(args) -> int:
    stop = StopRequest()
    stop.install()
    from autopilot.warmup import StartupCancelled
    try:
        app = build_app(args, stop.is_set)
    except StartupCancelled as exc:
        log.info("autopilot stopped before it was ready (on %s): %s", stop.signal_name, exc)
        return 0
    log.info("autopilot ready: instance %d, airframe %s, system id %d, HIL %s, GCS %s:%d -> %s:%d, "
             "API %s:%d -> %s:%d, zenoh %s, %s, HIL busy poll %g us", args.instance, app.airframe.name,
             app.system_id, app.config.hil, *_link_ports(app),
             "off" if app.telemetry is None else (args.zenoh_connect or "peer"),
             "ground truth" if args.use_ground_truth else "estimator", app.hil.busy_poll_s * 1e6)
    status = 0
    try:
        app.run(stop.is_set)
    except Exception as exc:
        log.error("autopilot stopped by an internal error at t=%.6f s: %s: %s",
                  app.time_us() / 1e6, type(exc).__name__, exc)
        log.debug("internal error", exc_info=True)
        status = EXIT_INTERNAL_ERROR
    finally:
        log.info("autopilot stopped: %s%s", app.summary(), f" (on {stop.signal_name})" if stop.signal_name else "")
        log.info("%s", app.stats.step_costs_line(app.instance))
    return status


def _link_ports(app) -> tuple:
    out = []
    for name in ("gcs", "api"):
        cfg = next(e for e in app.config.endpoints if e.name == name)
        out += [cfg.bind_host, cfg.bind_port, cfg.remote_host, cfg.remote_port]
    return tuple(out)


def main(argv: list[str] | None = None) -> int:
    return run_main("autopilot", build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
