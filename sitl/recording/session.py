"""Subscribing a recorder to Zenoh key expressions; samples land in a queue for the writer."""

from __future__ import annotations

import queue
import time

DEFAULT_KEYS = "sitl/**,autopilot/**"


def parse_key_list(text: str) -> list[str]:
    """'a/**, b/*/c' -> ['a/**', 'b/*/c']; ValueError for an empty list."""
    keys = [part.strip() for part in text.split(",") if part.strip()]
    if not keys:
        raise ValueError(f"no key expression in {text!r}")
    return keys


class SampleQueue:
    """Zenoh subscriber callbacks put (key, recv_wall_s, payload bytes) here; nothing else runs
    on Zenoh's threads, so a slow disk never stalls them."""

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._subscribers: list = []

    def subscribe(self, session, key_expressions: list[str]) -> None:
        for expression in key_expressions:
            self._subscribers.append(session.declare_subscriber(expression, self._on_sample))

    def _on_sample(self, sample) -> None:
        self._queue.put((str(sample.key_expr), time.time(), sample.payload.to_bytes()))

    def get(self, timeout_s: float):
        """The next sample, or None after timeout_s."""
        try:
            return self._queue.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def drain(self):
        """Every sample queued now, without waiting."""
        while True:
            try:
                yield self._queue.get_nowait()
            except queue.Empty:
                return

    def close(self) -> None:
        for subscriber in self._subscribers:
            try:
                subscriber.undeclare()
            except Exception:  # session already closed: nothing left to release
                pass
        self._subscribers.clear()
