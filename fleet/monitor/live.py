"""The monitor's Zenoh side: a client session subscribed to every vehicle's telemetry.

The session is a Zenoh *client* of the router (`sitl up` runs one on tcp/127.0.0.1:7447). A
client reconnects by itself when the router goes away and comes back. Opening fails at once when
the router is not up, so `open_client_retrying` (fleet/zenoh_router.py) retries until its deadline. Samples arrive on Zenoh's
threads; each one is folded into the model under a lock with its arrival time on the monotonic
clock, and a snapshot is taken under the same lock.
"""

from __future__ import annotations

import threading
import time

from contract import autopilot_keys
from contract import sitl_keys
from fleet.monitor.model import Fleet

# every key of every instance under both roots: truth, status, estimate and whatever else
SUBSCRIPTIONS = (f"{sitl_keys.ROOT}/*/*", f"{autopilot_keys.ROOT}/*/*")


class LiveFleet:
    """A Fleet fed by Zenoh subscriptions; close() (or `with`) ends them and the session."""

    def __init__(self, session):
        self._lock = threading.Lock()
        self._fleet = Fleet()
        self._session = session
        self._subscribers = [session.declare_subscriber(key, self._on_sample) for key in SUBSCRIPTIONS]

    def _on_sample(self, sample) -> None:  # on a Zenoh thread: never raise
        now_s = time.monotonic()
        try:
            key, payload = str(sample.key_expr), sample.payload.to_bytes()
        except Exception:  # a sample the binding cannot convert: count it like a bad key
            key, payload = "", b""
        with self._lock:
            self._fleet.ingest(key, payload, now_s)

    def snapshot(self, stale_after_s: float) -> dict:
        with self._lock:
            return self._fleet.snapshot(time.monotonic(), stale_after_s)

    def close(self) -> None:
        for subscriber in self._subscribers:
            try:
                subscriber.undeclare()
            except Exception:  # the session may already be gone; closing must not raise
                pass
        self._subscribers = []
        if self._session is not None:
            try:
                self._session.close()
            finally:
                self._session = None

    def __enter__(self) -> LiveFleet:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
