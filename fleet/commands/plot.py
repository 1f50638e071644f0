"""`sitl plot`: one PNG of a recorded flight, from a `sitl record` recording or a MAVLink
telemetry log (.tlog) (docs/recording.md)."""

from __future__ import annotations

from pathlib import Path

from contract.cli_support import CliError, add_log_level_option, instance_number


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "plot", help="draw a recording (from `sitl record`) or a .tlog as one PNG",
        description="Draw height, horizontal track, attitude, estimate error, setpoints against "
                    "the actual state and the motors of one instance into one PNG, from a "
                    "`sitl record` recording or a MAVLink telemetry log (a FILE ending .tlog).")
    add_log_level_option(parser)
    parser.add_argument("recording", type=Path, metavar="FILE",
                        help="recording from `sitl record`, or a .tlog")
    parser.add_argument("--out", type=Path, default=Path("flight.png"),
                        help="PNG to write (default %(default)s)")
    parser.add_argument("--instance", type=instance_number, default=0,
                        help="vehicle instance to draw (default 0; in a .tlog: system id 1+i)")
    parser.add_argument("--plan", type=Path, default=None,
                        help="a QGroundControl .plan or QGC WPL 110 file: its waypoints, geofence and rally "
                             "points are drawn on the track panel")
    parser.add_argument("--home", default=None, metavar="LAT,LON,ALT",
                        help="the NED origin of the track for --plan: the simulator's --home "
                             "(default the simulator's default home)")
    parser.set_defaults(handler=run)


def _overlay(args):
    """The --plan overlay, or None; CliError for a bad plan or home."""
    if args.plan is None:
        return None
    from fleet.recording.plan_overlay import plan_overlay
    from gcs_scripts.plan_files import PlanFileError, load_plan
    from sitl.geo import DEFAULT_HOME, parse_home

    try:
        home = parse_home(args.home) if args.home is not None else DEFAULT_HOME
    except ValueError as exc:
        raise CliError(f"--home: {exc}") from None
    try:
        return plan_overlay(load_plan(args.plan), home.lat_deg, home.lon_deg)
    except PlanFileError as exc:
        raise CliError(f"--plan: {exc}") from None


def _load(path: Path, instance: int):
    """(FlightData, what was read) for a .tlog or a recording."""
    from fleet.recording.flight_data import flight_from_recording
    from fleet.recording.reader import read_recording
    from fleet.recording.tlog_reader import flight_from_tlog, is_tlog

    if is_tlog(path):
        return flight_from_tlog(path, instance), "tlog"
    recording = read_recording(path)
    return flight_from_recording(recording, instance), f"{len(recording.samples)} samples"


def run(args) -> int:
    from fleet.recording.plot import PlotError, draw_flight
    from fleet.recording.reader import RecordingError

    overlay = _overlay(args)
    try:
        flight, what = _load(args.recording, args.instance)
        flight.plan = overlay
        for warning in flight.warnings:
            print(f"sitl plot: {args.recording}: {warning}", flush=True)
        out = draw_flight(flight, args.out)
    except (RecordingError, PlotError) as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    print(f"sitl plot: wrote {out} ({what})", flush=True)
    return 0
