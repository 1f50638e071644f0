"""`sitl record`: every Zenoh sample of the chosen keys into a JSON Lines recording.

Stops on Ctrl-C, SIGTERM or after --duration wall seconds; flushes, prints per-key samples, seq
gaps (dropped samples) and malformed payloads, and the reconnects to the router, exit 0. When
the router goes away the recorder keeps running, says so, and goes on recording into the same
file once the router is back (fleet/recording/session.py). File format: docs/recording.md.
"""

from __future__ import annotations

import time
from pathlib import Path

from contract.cli_support import CliError, StopRequest, add_log_level_option
from fleet.zenoh_router import add_router_option

PROGRESS_INTERVAL_S = 5.0   # wall seconds between progress lines
POLL_S = 0.1                # wall seconds: longest wait for a sample before checking for a stop
LINK_POLL_S = 0.25          # wall seconds between looks at the link to the router


def register(subparsers) -> None:
    from fleet.recording.session import DEFAULT_KEYS

    parser = subparsers.add_parser(
        "record", help="record Zenoh telemetry to a JSON Lines file",
        description="Subscribe to Zenoh key expressions and write every sample to FILE (JSON Lines, "
                    "docs/recording.md) until Ctrl-C, SIGTERM or --duration; print a summary "
                    "with the samples, seq gaps (dropped samples) and malformed payloads per key. "
                    "Survives a router restart: recording goes on into FILE once it is back.")
    add_log_level_option(parser)
    parser.add_argument("--out", type=Path, required=True, metavar="FILE", help="recording to write")
    add_router_option(parser)
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall seconds (default: until Ctrl-C / SIGTERM)")
    parser.add_argument("--keys", default=DEFAULT_KEYS,
                        help="comma-separated key expressions (default %(default)s)")
    parser.set_defaults(handler=run)


def _progress_line(writer, link, started_s: float) -> str:
    elapsed_s = time.monotonic() - started_s
    rates = ", ".join(f"{key} {c.samples / elapsed_s:.0f} Hz"
                      for key, c in sorted(writer.sequences.keys.items()))
    link_note = "" if link.up else "; no router (waiting for it)"
    return (f"sitl record: {elapsed_s:5.1f} s, {writer.sequences.total_samples} samples, "
            f"dropped {writer.sequences.total_dropped}; {rates or 'nothing received yet'}{link_note}")


def _link_line(change, endpoint: str, elapsed_s: float) -> str:
    if not change.up:
        return (f"sitl record: {elapsed_s:5.1f} s, link to the router at {endpoint} lost; "
                "still recording, waiting for it to come back")
    down = f" after {change.down_s:.1f} s" if change.down_s is not None else ""
    return (f"sitl record: {elapsed_s:5.1f} s, link to the router at {endpoint} back{down} "
            f"(reconnect {change.reconnects})")


def _watch_link(link, writer, endpoint: str, started_s: float) -> None:
    """Report a change of the router link on stdout and in the recording."""
    from fleet.recording.writer import LINK_KEY

    change = link.poll()
    if change is not None:
        print(_link_line(change, endpoint, time.monotonic() - started_s), flush=True)
        writer.write_event(LINK_KEY, change.as_payload())


def _record_until_stopped(samples, writer, link, stop, duration_s: float | None,
                          endpoint: str) -> float:
    """Write samples until stop / duration; the wall seconds recorded."""
    started_s = time.monotonic()
    next_progress_s = started_s + PROGRESS_INTERVAL_S
    next_link_s = started_s + LINK_POLL_S
    while not stop.is_set():
        now_s = time.monotonic()
        if duration_s is not None and now_s - started_s >= duration_s:
            break
        if now_s >= next_link_s:
            _watch_link(link, writer, endpoint, started_s)
            next_link_s = now_s + LINK_POLL_S
        if now_s >= next_progress_s:
            print(_progress_line(writer, link, started_s), flush=True)
            next_progress_s += PROGRESS_INTERVAL_S
        item = samples.get(POLL_S)
        if item is not None:
            writer.write(*item)
        else:
            writer.flush()
    return time.monotonic() - started_s


def _print_summary(writer, link, why: str, elapsed_s: float, out: Path) -> None:
    tracker = writer.sequences
    print(f"sitl record: {why}; {tracker.total_samples} samples in {elapsed_s:.1f} s "
          f"to {out}, dropped {tracker.total_dropped}, malformed {tracker.total_malformed()}, "
          f"reconnects {link.reconnects}", flush=True)
    for line in tracker.summary_lines(elapsed_s):
        print(f"  {line}", flush=True)


def run(args) -> int:
    from contract.zenoh_session import close_session
    from fleet.recording.session import RouterLink, SampleQueue, parse_key_list
    from fleet.recording.writer import RecordingWriteError, RecordingWriter
    from fleet.zenoh_router import ZenohError, open_client

    if args.duration is not None and not args.duration > 0:
        raise CliError(f"--duration must be a positive number of seconds, got {args.duration:g}")
    try:
        key_expressions = parse_key_list(args.keys)
    except ValueError as exc:
        raise CliError(f"--keys: {exc}") from None
    if not args.out.parent.is_dir():
        raise CliError(f"--out {args.out}: directory {args.out.parent} does not exist")
    stop = StopRequest()
    stop.install()
    try:
        session = open_client(args.zenoh_connect)
    except ZenohError as exc:
        raise CliError(str(exc)) from None
    samples = SampleQueue()
    link = RouterLink(session)
    try:
        with RecordingWriter(args.out, key_expressions) as writer:
            try:
                samples.subscribe(session, key_expressions)
            except Exception as exc:  # zenoh rejects a malformed key expression
                raise CliError(f"--keys: cannot subscribe to {args.keys!r}: {exc}") from None
            print(f"sitl record: recording {', '.join(key_expressions)} from {args.zenoh_connect} "
                  f"to {args.out}", flush=True)
            elapsed_s = _record_until_stopped(samples, writer, link, stop, args.duration,
                                              args.zenoh_connect)
            samples.close()
            for item in samples.drain():
                writer.write(*item)
            why = f"{stop.signal_name} received" if stop.is_set() else "duration reached"
            writer.write_summary(elapsed_s, link.reconnects, why)
    except RecordingWriteError as exc:
        raise CliError(str(exc)) from None
    finally:
        samples.close()
        close_session(session)   # on the way out: an error closing changes nothing recorded
    _print_summary(writer, link, why, elapsed_s, args.out)
    return 0
