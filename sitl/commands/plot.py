"""`sitl plot`: one PNG of a recorded flight (docs/recording.md)."""

from __future__ import annotations

from pathlib import Path


def register(subparsers) -> None:
    from mavsitl_common.cli_support import instance_number
    from sitl.cli import add_log_level_option

    parser = subparsers.add_parser(
        "plot", help="draw a recording (from `sitl record`) as one PNG",
        description="Draw height, horizontal track, attitude, estimate error and motor speeds of "
                    "one instance of a `sitl record` recording into one PNG.")
    add_log_level_option(parser)
    parser.add_argument("recording", type=Path, metavar="FILE", help="recording from `sitl record`")
    parser.add_argument("--out", type=Path, default=Path("flight.png"),
                        help="PNG to write (default %(default)s)")
    parser.add_argument("--instance", type=instance_number, default=0,
                        help="vehicle instance to draw (default 0)")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from sitl.cli import CliError
    from sitl.recording.plot import PlotError, plot_flight
    from sitl.recording.reader import RecordingError, read_recording

    try:
        recording = read_recording(args.recording)
        if recording.truncated_last_line:
            print(f"sitl plot: {args.recording}: truncated last line skipped", flush=True)
        out = plot_flight(recording, args.out, args.instance)
    except (RecordingError, PlotError) as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    print(f"sitl plot: wrote {out} ({len(recording.samples)} samples)", flush=True)
    return 0
