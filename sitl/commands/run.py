"""`sitl run`: one simulator instance serving PX4's HIL protocol on 127.0.0.1:4560+instance."""

from __future__ import annotations

import argparse
import gc
import logging
import math

from contract.busy_poll import ENV_VAR, SIM_DEFAULT_US, add_busy_poll_option, busy_poll_s_for_cli, flag_us
from contract.cli_support import (EXIT_INTERNAL_ERROR, CliError, StopRequest, add_log_level_option,
                                  instance_number, non_negative_number, port_number)
from contract.ports import hil_port
from sitl.physics_rate import DEFAULT_PHYSICS_HZ

log = logging.getLogger("sitl.run")


def _vector3(text: str) -> tuple[float, float, float]:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N,E,D in m/s (3 numbers), got {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected N,E,D in m/s (3 finite numbers), got {text!r}")
    return values


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "run", help="run one simulator instance (PX4 HIL protocol, lockstep)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        description="Simulate one multirotor and serve PX4's simulator protocol on "
                    "127.0.0.1:4560+instance: HIL_SENSOR (250 Hz), HIL_GPS (10 Hz) and "
                    "HIL_STATE_QUATERNION (50 Hz, SET_MESSAGE_INTERVAL) out, "
                    "HIL_ACTUATOR_CONTROLS in, in lockstep. The autopilot speaks first "
                    "(HEARTBEAT). Ground truth is published over Zenoh on sitl/INSTANCE/truth. "
                    "Stop with Ctrl-C or SIGTERM. Protocol: docs/hil.md.")
    parser.add_argument("--airframe", default="quad_x",
                        help="bundled airframe name (see `sitl airframes`) or path to a .toml file")
    parser.add_argument("--instance", type=instance_number, default=0,
                        help="instance number i: HIL port 4560+i, Zenoh keys sitl/i/*")
    parser.add_argument("--speed", type=non_negative_number, default=1.0,
                        help="1 = real time, k = k x real time, 0 = as fast as the autopilot replies")
    parser.add_argument("--seed", type=int, default=0, help="seed of sensor noise and turbulence")
    parser.add_argument("--tcp", action="store_true",
                        help="listen on TCP (the autopilot connects, like jMAVSim / Gazebo) instead of UDP")
    parser.add_argument("--no-lockstep", action="store_true",
                        help="run free in real time (x speed) with the latest actuator values")
    parser.add_argument("--wind", type=_vector3, default=(0.0, 0.0, 0.0), metavar="N,E,D",
                        help="mean wind, NED m/s (the velocity of the air)")
    parser.add_argument("--turbulence", type=non_negative_number, default=0.0, metavar="M_S",
                        help="turbulence standard deviation per axis, m/s")
    parser.add_argument("--home", default=None, metavar="LAT,LON,ALT",
                        help="home: latitude, longitude (deg), altitude AMSL (m); default PX4's "
                             "SITL home 47.397742,8.545594,488")
    parser.add_argument("--physics-hz", type=int, default=DEFAULT_PHYSICS_HZ,
                        help="physics substep rate, a multiple of the 250 Hz sensor rate")
    parser.add_argument("--no-noise", action="store_true", help="exact sensor readings (no noise, no bias)")
    parser.add_argument("--gps-profile", default="px4", metavar="NAME",
                        help="GPS receiver errors: px4 (PX4 SITL's F9P-based receiver, ~2.5 cm; default) or "
                             "standalone (0.2 m white plus a 0.3 m, 60 s wander per axis; docs/sensors.md)")
    parser.add_argument("--hil-port", type=port_number, default=None, metavar="PORT",
                        help="HIL port (default 4560 + instance)")
    parser.add_argument("--zenoh-connect", default=None, metavar="ENDPOINT",
                        help="Zenoh router to join, e.g. tcp/127.0.0.1:7447 (sitl up's); "
                             "subscribers then go through it")
    parser.add_argument("--zenoh-listen", default=None, metavar="ENDPOINT",
                        help="Zenoh endpoint to listen on; default tcp/127.0.0.1:7450+instance "
                             "standalone (subscribers connect there), an OS-chosen loopback "
                             "port with --zenoh-connect")
    parser.add_argument("--no-zenoh", action="store_true", help="publish nothing over Zenoh")
    parser.add_argument("--fault", action="append", default=None, metavar="SPEC",
                        help="inject a fault the autopilot is not told about (repeatable), e.g. "
                             "motor:2@t=30, prop:0:0.3@t=20, gps-jam@t=40+15, gps-spoof:5,0,0@t=40, "
                             "gust:8,0,0:rise=1@t=10+3, clear@t=60 (sim time, s; docs/faults.md); "
                             "more at run time with `sitl fault` over Zenoh (sitl/INSTANCE/fault)")
    add_busy_poll_option(parser, f"{ENV_VAR} or {SIM_DEFAULT_US:g}")
    add_log_level_option(parser)
    parser.set_defaults(handler=run)


def run(args) -> int:
    stop = StopRequest()
    stop.install()
    sim, link, telemetry, airframe_name = build(args)
    try:
        log.info("sitl ready: instance %d, airframe %s, HIL %s %s:%d (waiting for the autopilot's "
                 "HEARTBEAT), physics %d Hz, speed %s, %s (busy poll %g us), seed %d, zenoh %s",
                 args.instance, airframe_name, link.transport.kind.upper(),
                 *link.transport.local_address, args.physics_hz,
                 "unthrottled" if args.speed == 0 else f"{args.speed:g}x",
                 "no lockstep" if args.no_lockstep else "lockstep", link.busy_poll_s * 1e6, args.seed,
                 "off" if telemetry is None else _zenoh_description(telemetry))
        gc.freeze()     # start-up objects live for the whole run: keep them out of GC passes
        sim.run(stop.is_set)
    except Exception as exc:
        log.error("simulation stopped by an internal error at sim t=%.6f s: %s: %s",
                  sim.t_us / 1e6, type(exc).__name__, exc)
        log.debug("internal error", exc_info=True)
        return EXIT_INTERNAL_ERROR
    finally:
        log.info("sitl stopped: %s%s", sim.summary(),
                 f" (on {stop.signal_name})" if stop.signal_name else "")
        log.info("%s", sim.times.step_costs_line(sim.steps, args.instance))
        link.close()
        if telemetry is not None:
            telemetry.close()
    return 0


def _zenoh_description(telemetry) -> str:
    if not telemetry.is_open:
        return "off (failed to open)"
    where = f"listening on {telemetry.listen_endpoint}"
    if telemetry.connect_endpoint:
        return f"{where}, connecting to {telemetry.connect_endpoint}"
    return where


def build(args):
    """(Simulation, HilLink, ZenohTelemetry | None, airframe name) from the parsed arguments;
    CliError for anything the user can fix."""
    from sitl.actuators import ActuatorMap
    from sitl.airframe import AirframeError, load_airframe
    from sitl.dynamics.vehicle import PhysicsParams, Vehicle
    from sitl.environment import Wind
    from sitl.faults.inbox import FaultInbox
    from sitl.faults.injector import FaultInjector
    from sitl.geo import DEFAULT_HOME, parse_home
    from sitl.hil_link import HilLink, LinkCounters, LinkError, open_transport
    from sitl.hil_messages import HilPacker
    from sitl.lockstep import START_TIME_US, LoopConfig, Simulation
    from sitl.sensors import GPS_PROFILES, SensorParams, SensorSuite
    from sitl.telemetry import ZenohTelemetry
    from sitl.warmup import warm_up_dynamics

    try:
        airframe = load_airframe(args.airframe)
    except AirframeError as exc:
        raise CliError(f"--airframe {args.airframe}: {exc}") from None
    fault_specs = parse_fault_options(args.fault or (), len(airframe.rotors))
    try:
        home = parse_home(args.home) if args.home is not None else DEFAULT_HOME
    except ValueError as exc:
        raise CliError(f"--home: {exc}") from None
    try:
        config = LoopConfig(speed=args.speed, lockstep=not args.no_lockstep,
                            physics_hz=args.physics_hz)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    try:
        gps = GPS_PROFILES.get(args.gps_profile)
        if gps is None:
            raise CliError(f"--gps-profile {args.gps_profile!r}: not one of {', '.join(sorted(GPS_PROFILES))}")
        sensors = SensorSuite(home, seed=args.seed, noise=not args.no_noise, params=SensorParams(gps=gps))
        wind = Wind(args.wind, args.turbulence, seed=args.seed)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    vehicle = Vehicle(airframe, PhysicsParams(home_alt_m=home.alt_m))   # body drag at the air density flown
    actuators = ActuatorMap(airframe)
    warm_up_dynamics(airframe, config.physics_hz)
    counters = LinkCounters()
    port = args.hil_port if args.hil_port is not None else hil_port(args.instance)
    try:
        transport = open_transport(args.tcp, "127.0.0.1", port, counters)
    except LinkError as exc:
        raise CliError(str(exc)) from None
    packer = HilPacker()
    link = HilLink(transport, counters, packer,
                   busy_poll_s=busy_poll_s_for_cli(flag_us(args), SIM_DEFAULT_US))
    inbox = None if args.no_zenoh else FaultInbox(len(airframe.rotors))
    faults = FaultInjector(vehicle, sensors.gps.interference, inbox)
    for spec in fault_specs:     # given before the run: scheduled at the loop's first step time
        faults.add(spec, now_us=START_TIME_US)
    telemetry = None
    if not args.no_zenoh:
        telemetry = ZenohTelemetry(args.instance, args.zenoh_connect, args.zenoh_listen,
                                   fault_inbox=inbox)
        telemetry.start()       # synchronous, a few ms; a failure only turns telemetry off
    sim = Simulation(config, vehicle, actuators, sensors, wind, home, link, packer, telemetry,
                     faults=faults)
    return sim, link, telemetry, airframe.name


def parse_fault_options(texts, n_rotors: int) -> list:
    """The FaultSpecs of the --fault options; CliError (one line) for the first bad one."""
    from sitl.faults.spec import FaultSpecError, parse_fault_spec

    specs = []
    for text in texts:
        try:
            specs.append(parse_fault_spec(text, n_rotors))
        except FaultSpecError as exc:
            raise CliError(f"--fault {exc}") from None
    return specs
