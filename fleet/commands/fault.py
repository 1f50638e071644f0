"""`sitl fault`: inject a fault into a running simulator over Zenoh (`sitl/{i}/fault`).

Each spec is checked here first (sitl/faults/spec.py, the language of `sitl run --fault`), then
sent as the payload of a get on the instance's fault key; the simulator checks it against its
vehicle, queues it for its next step and answers with its acknowledgement, which is printed.
Exit 0 when every spec was accepted; 2 with one stderr line for a bad spec, a rejection or no
answer. docs/faults.md.
"""

from __future__ import annotations

import json
import time

from contract.cli_support import CliError, add_log_level_option, instance_number, positive_number
from contract.sitl_keys import fault_key
from fleet.zenoh_router import add_router_option

DEFAULT_TIMEOUT_S = 5.0    # wall s to wait for the router and for each answer
RETRY_S = 0.2              # wall s between gets that found no simulator (its queryable not yet known)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "fault", help="inject a fault into a running simulator over Zenoh",
        description="Send fault specs to simulator INSTANCE on its Zenoh key sitl/INSTANCE/fault and "
                    "print what it acknowledged. Specs as `sitl run --fault`: motor:I, prop:I:F, "
                    "gps-jam, gps-spoof:N,E,D[:vel=VN,VE,VD][:ramp=S], gust:N,E,D[:rise=S], clear; "
                    "each with @t=START[+DURATION] or @+DURATION in sim-time seconds (none: from the "
                    "next step until cleared). docs/faults.md.")
    add_log_level_option(parser)
    parser.add_argument("specs", nargs="*", metavar="SPEC", help="fault specs, sent in order")
    parser.add_argument("--clear", action="store_true",
                        help="end every fault of the simulator (sent before any SPEC)")
    parser.add_argument("--instance", type=instance_number, default=0,
                        help="simulator instance (default %(default)s)")
    add_router_option(parser, "; a standalone `sitl run --instance i` listens on tcp/127.0.0.1:7450+i")
    parser.add_argument("--timeout", type=positive_number, default=DEFAULT_TIMEOUT_S, metavar="S",
                        help="wall seconds to wait for the router and for each answer (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print each answer as JSON (one line)")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from fleet.zenoh_router import join_router
    from sitl.faults.spec import FaultSpecError, parse_fault_spec

    texts = (["clear"] if args.clear else []) + list(args.specs)
    if not texts:
        raise CliError("give a fault SPEC (e.g. motor:2@t=30) or --clear")
    try:
        for text in texts:
            parse_fault_spec(text)
    except FaultSpecError as exc:
        raise CliError(str(exc)) from None
    session = join_router(args.zenoh_connect, time.monotonic() + args.timeout)
    try:
        for text in texts:
            reply = _ask(session, args, text)
            if args.json:
                print(json.dumps(reply, separators=(",", ":")), flush=True)
            if not reply.get("ok"):
                raise CliError(f"instance {args.instance} rejected it: {reply.get('error')}")
            if not args.json:
                print(_describe(args.instance, reply), flush=True)
    finally:
        session.close()
    return 0


def _ask(session, args, text: str) -> dict:
    """The simulator's answer to one spec; CliError when none comes within --timeout."""
    key = fault_key(args.instance)
    deadline_s = time.monotonic() + args.timeout
    while True:
        started_s = time.monotonic()
        replies = list(session.get(key, payload=text.encode(), timeout=args.timeout))
        for reply in replies:
            if reply.ok is None:
                continue
            try:
                answer = json.loads(reply.ok.payload.to_bytes())
            except ValueError:
                raise CliError(f"{key} answered something that is not JSON") from None
            if isinstance(answer, dict):
                return answer
        # no queryable matched (the get returns at once): not known yet, or no simulator; a get
        # that ran into its timeout may have reached one, so it is not repeated
        now_s = time.monotonic()
        if now_s - started_s >= args.timeout or now_s + RETRY_S > deadline_s:
            raise CliError(f"no simulator answered on {key} within {args.timeout:g} s (is `sitl run "
                           f"--instance {args.instance}` running and joined to {args.zenoh_connect}?)")
        time.sleep(RETRY_S)


def _describe(instance: int, reply: dict) -> str:
    """One line for a human: what the simulator accepted, when it acts, what it held before."""
    now_s = reply.get("sim_time_usec", 0) / 1e6
    start, end = reply.get("start_usec"), reply.get("end_usec")
    when = "from the next step" if start is None else f"from sim t={start / 1e6:.3f} s"
    when += " until cleared" if end is None else f" to {end / 1e6:.3f} s"
    if reply.get("kind") == "clear":
        when = "at the next step" if start is None else f"at sim t={start / 1e6:.3f} s"
    before = ", ".join(f"{f['spec']} ({f['state']})" for f in reply.get("faults", ())) or "none"
    return (f"sitl fault: instance {instance} at sim t={now_s:.3f} s accepted {reply.get('spec')} "
            f"{when}; faults before it: {before}")
