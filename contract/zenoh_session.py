"""Zenoh session setup `sitl` and `autopilot` share: every session stays on this machine
(multicast scouting off, endpoints given explicitly), and closing one never raises."""

from __future__ import annotations

import json

LOOPBACK_ANY_PORT = "tcp/127.0.0.1:0"   # Zenoh listen endpoint: loopback only, an OS-chosen free port
# Reconnection to a lost router: zenoh's default backs off from 1 s to 4 s between attempts, so
# a publisher or subscriber could stay away up to 4 s after its router is back; an attempt on a
# loopback or LAN port costs next to nothing, so every session retries within 0.2 .. 1 s.
RETRY_INIT_MS = 200        # wall ms before the first attempt to reach a lost router again
RETRY_MAX_MS = 1000        # wall ms at most between attempts (zenoh's default: 4000)
RETRY_FACTOR = 2           # growth of the wait between attempts


def session_config(mode: str, listen: list[str] | tuple[str, ...] = (),
                   connect: list[str] | tuple[str, ...] = (), *,
                   scouting_delay_ms: int | None = None, connect_timeout_ms: int | None = None):
    """A zenoh.Config in `mode` ("peer", "client" or "router") listening on `listen` and
    connecting to `connect`, multicast scouting off, a lost router retried within RETRY_MAX_MS. scouting_delay_ms, when given, replaces
    zenoh's wait for peers at open (0: open at once, connect in the background);
    connect_timeout_ms bounds how long open waits for the connect endpoints (zenoh keeps
    retrying on its own threads after it)."""
    import zenoh

    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("scouting/multicast/enabled", "false")
    if scouting_delay_ms is not None:
        config.insert_json5("scouting/delay", json.dumps(int(scouting_delay_ms)))
    if connect_timeout_ms is not None:
        config.insert_json5("connect/timeout_ms", json.dumps(int(connect_timeout_ms)))
    config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
        config.insert_json5("connect/retry", json.dumps({
            "period_init_ms": RETRY_INIT_MS, "period_max_ms": RETRY_MAX_MS,
            "period_increase_factor": RETRY_FACTOR}))
    return config


def close_session(session) -> Exception | None:
    """Close a zenoh.Session (None: nothing to close); the error it raised, if any, is returned
    rather than raised, since a close runs on the way out."""
    if session is None:
        return None
    try:
        session.close()
    except Exception as exc:  # zenoh raises its own error types
        return exc
    return None


def has_subscribers(publisher) -> bool:
    """True while some subscriber anywhere matches the publisher's key (Zenoh's matching status:
    known from the routing declarations, a ~2 us query, updated within a millisecond of a
    subscriber coming or going). The high-rate keys skip encoding and putting a sample nobody
    would receive. A publisher that cannot answer counts as listened to, so that its put runs
    and reports the problem."""
    try:
        return bool(publisher.matching_status.matching)
    except Exception:  # zenoh raises its own error types
        return True
