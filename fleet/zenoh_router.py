"""The Zenoh session `sitl up` runs: an embedded router, or a client of an existing router; and
the --zenoh-connect option and the join of the tools that use such a router.

An embedded router is a zenoh session opened in mode "router", listening on loopback TCP
(tcp/127.0.0.1:7447 by default), with multicast scouting off so nothing leaves the machine; it
may also connect to another router (zenohd or another stack's), which links the two networks. The
simulators and autopilots it starts join it with `--zenoh-connect`. The same session also serves
the launcher itself (readiness, the demo's ground-truth subscription).
"""

from __future__ import annotations

import socket
import time

from contract.cli_support import CliError
from contract.ports import ROUTER_ENDPOINT
from contract.zenoh_session import session_config as shared_session_config

DEFAULT_LISTEN = ROUTER_ENDPOINT  # zenoh's default router port, loopback only (contract/ports.py)
OPEN_RETRY_S = 0.5  # wall s between attempts to reach a router that is not up
OPEN_PROGRESS_S = 5.0  # wall s between two "still waiting for the router" reports
ROUTER_HINT = "(is `sitl up` running, or give --zenoh-connect)"


class ZenohError(Exception):
    """The Zenoh session could not be opened; the message says why."""


def parse_tcp_endpoint(endpoint: str) -> tuple[str, int]:
    """'tcp/HOST:PORT' -> (host, port); ZenohError for anything else."""
    proto, sep, address = endpoint.partition("/")
    host, colon, port_text = address.rpartition(":")
    if proto != "tcp" or not sep or not colon or not host:
        raise ZenohError(f"endpoint {endpoint!r} is not of the form tcp/HOST:PORT")
    try:
        port = int(port_text)
    except ValueError:
        raise ZenohError(f"endpoint {endpoint!r}: port {port_text!r} is not a number") from None
    if not 0 < port < 65536:
        raise ZenohError(f"endpoint {endpoint!r}: port {port} is outside 1..65535")
    return host.strip("[]"), port


def check_listen_port_free(endpoint: str) -> None:
    """Fail clearly (instead of inside zenoh) when the router's TCP port is already taken."""
    host, port = parse_tcp_endpoint(endpoint)
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise ZenohError(
                f"cannot listen on {endpoint}: {exc.strerror or exc} (another router or `sitl up` running? "
                "use --zenoh-listen with another port, or --zenoh-connect to join it)"
            ) from None


def free_tcp_endpoint(host: str = "127.0.0.1") -> str:
    """A tcp/HOST:PORT endpoint on a port the kernel reports free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return f"tcp/{host}:{probe.getsockname()[1]}"


def session_config(mode: str, listen: list[str] | None = None, connect: list[str] | None = None):
    """A zenoh.Config: mode 'router' or 'client', the given endpoints, multicast scouting off."""
    return shared_session_config(mode, listen=list(listen or []), connect=list(connect or []))


def open_router(listen: str = DEFAULT_LISTEN, connect: str | None = None):
    """Open the embedded router listening on `listen`, linked to the router at `connect` when
    given (two routers so linked route every key both ways: a fleet spread over several stacks
    or machines is one network); returns the zenoh.Session."""
    import zenoh

    check_listen_port_free(listen)
    if connect is not None:
        parse_tcp_endpoint(connect)
    try:
        return zenoh.open(session_config("router", listen=[listen], connect=[connect] if connect else []))
    except Exception as exc:  # zenoh raises ZError with the transport's message
        link = f" linked to {connect}" if connect else ""
        raise ZenohError(f"cannot start the Zenoh router on {listen}{link}: {exc}") from exc


def open_client(connect: str):
    """Join the router at `connect` as a client; returns the zenoh.Session."""
    import zenoh

    parse_tcp_endpoint(connect)
    try:
        return zenoh.open(session_config("client", connect=[connect]))
    except Exception as exc:
        raise ZenohError(f"cannot reach the Zenoh router at {connect}: {exc}") from exc


def open_client_retrying(connect: str, deadline_s: float | None, progress=None,
                         first_progress_s: float = OPEN_PROGRESS_S):
    """A client session of the router at `connect`, retrying until deadline_s (monotonic s;
    None: forever); ZenohError with the last failure when the deadline passes. progress, if
    given, is called with the seconds waited, first after first_progress_s, then every
    OPEN_PROGRESS_S while the router is not up."""
    start_s = time.monotonic()
    next_progress_s = start_s + first_progress_s
    while True:
        try:
            return open_client(connect)
        except ZenohError:
            now_s = time.monotonic()
            if deadline_s is not None and now_s + OPEN_RETRY_S > deadline_s:
                raise
            if progress is not None and now_s >= next_progress_s:
                next_progress_s = now_s + OPEN_PROGRESS_S
                progress(now_s - start_s)
        time.sleep(OPEN_RETRY_S)


def add_router_option(parser, note: str = "") -> None:
    """The --zenoh-connect ENDPOINT option of the tools that join a router (default: `sitl
    up`'s); `note` is added to its help."""
    parser.add_argument("--zenoh-connect", metavar="ENDPOINT", default=DEFAULT_LISTEN,
                        help="the Zenoh router to join (default %(default)s, the one `sitl up` "
                             f"runs){note}")


def join_router(endpoint: str, deadline_s: float | None, progress=None):
    """open_client_retrying(endpoint, deadline_s, progress) for a command line: CliError (one
    line) for an endpoint not of the form tcp/HOST:PORT, or with ROUTER_HINT when no router
    answered by deadline_s (monotonic s; None: wait forever)."""
    try:
        parse_tcp_endpoint(endpoint)
    except ZenohError as exc:
        raise CliError(str(exc)) from None
    try:
        return open_client_retrying(endpoint, deadline_s, progress)
    except ZenohError as exc:
        raise CliError(f"{exc} {ROUTER_HINT}") from None
