"""Waiting on an outside client's flight in wall time (the clients' own calls do not block on the
vehicle): poll a condition, fail naming what was awaited and the state it was in."""
from __future__ import annotations

import time

POLL_WALL_S = 0.05


def wait_for(what: str, condition, timeout_s: float, status=lambda: ""):
    """condition()'s first truthy value within timeout_s wall seconds, else AssertionError."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(POLL_WALL_S)
    raise AssertionError(f"timed out after {timeout_s:g} s wall waiting for {what} {status()}")
