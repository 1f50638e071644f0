"""Keys the recorder does not record by default, counted in the bench's own Zenoh session."""
from __future__ import annotations

import threading

from .key_kinds import kind_and_instance


class KeyCounter:
    """Counts the samples of each key of a key expression on an open session (a callback that
    only counts, on Zenoh's thread)."""

    def __init__(self, session, expression: str):
        self.counts: dict[str, int] = {}
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(expression, self._on_sample)

    def _on_sample(self, sample) -> None:
        key = str(sample.key_expr)
        with self._lock:
            self.counts[key] = self.counts.get(key, 0) + 1

    def take(self) -> dict[str, int]:
        """The counts so far, reset to zero."""
        with self._lock:
            counts, self.counts = self.counts, {}
        return counts

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except Exception:   # the session may be closing already
            pass


def kinds_of_counts(counts: dict[str, int], wall_s: float) -> dict[str, dict[int, float]]:
    """{kind: {instance: Hz}} from per-key counts over wall_s."""
    kinds: dict[str, dict[int, float]] = {}
    for key, count in counts.items():
        split = kind_and_instance(key)
        if split is not None:
            kind, instance = split
            kinds.setdefault(kind, {})[instance] = count / wall_s
    return kinds
