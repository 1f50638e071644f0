"""Bounded waits on Zenoh conditions, instead of fixed sleeps.

A subscriber declared in the test's session reaches a remote publisher through the routing
declarations exchanged when the sessions link up; the test cannot see the remote's view, but it
can see the other direction of the same exchange: a publisher declared here on a key the remote
subscribes to (every simulator subscribes to sitl/{i}/reset, every autopilot to mavlink/{i}/in)
reports a match once the remote's declarations have arrived, i.e. once the link is up and both
sides' declarations are flowing. `wait_for_remote_subscriber` waits for that, never puts.
"""

from __future__ import annotations

import time

POLL_S = 0.01


def wait_until(condition, timeout_s: float, what: str, status=lambda: ""):
    """condition()'s first true value within timeout_s wall seconds; AssertionError naming
    `what` (and status()) otherwise."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"timed out after {timeout_s:g} s wall waiting for {what} {status()}".rstrip())
        time.sleep(POLL_S)


def wait_for_remote_subscriber(session, key: str, timeout_s: float = 10.0) -> float:
    """Wait until `session` knows a subscriber on `key` in another session (its own subscribers
    do not count); the wall seconds it took."""
    import zenoh

    start = time.monotonic()
    probe = session.declare_publisher(key, allowed_destination=zenoh.Locality.REMOTE)
    try:
        wait_until(lambda: probe.matching_status.matching, timeout_s, f"a subscriber on {key} to reach this session")
    finally:
        probe.undeclare()
    return time.monotonic() - start
