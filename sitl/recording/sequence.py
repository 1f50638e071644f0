"""Per-key sequence accounting: samples lost between publisher and recorder, from `seq`."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class KeyCounts:
    """What one key delivered: samples, how many its `seq` says were missed, restarts."""
    samples: int = 0
    with_seq: int = 0          # samples that carried an integer `seq`
    dropped: int = 0           # seq numbers skipped between consecutive samples
    seq_restarts: int = 0      # seq went backwards or repeated (publisher restarted)
    last_seq: int | None = None


class SequenceTracker:
    """Counts samples per key and the gaps in their `seq` (0, 1, 2 ... per publisher)."""

    def __init__(self) -> None:
        self.keys: dict[str, KeyCounts] = {}

    def add(self, key: str, seq) -> None:
        counts = self.keys.get(key)
        if counts is None:
            counts = self.keys[key] = KeyCounts()
        counts.samples += 1
        if isinstance(seq, bool) or not isinstance(seq, int):
            return
        counts.with_seq += 1
        last = counts.last_seq
        if last is not None:
            if seq > last:
                counts.dropped += seq - last - 1
            else:
                counts.seq_restarts += 1
        counts.last_seq = seq

    @property
    def total_samples(self) -> int:
        return sum(c.samples for c in self.keys.values())

    @property
    def total_dropped(self) -> int:
        return sum(c.dropped for c in self.keys.values())

    def summary_lines(self, elapsed_s: float | None = None) -> list[str]:
        """One line per key, sorted: samples, rate over elapsed_s, dropped (or no seq)."""
        lines = []
        width = max((len(k) for k in self.keys), default=0)
        for key in sorted(self.keys):
            c = self.keys[key]
            rate = (f", {c.samples / elapsed_s:6.1f} Hz" if elapsed_s and elapsed_s > 0 else "")
            if c.with_seq:
                gaps = f"dropped {c.dropped}"
                if c.seq_restarts:
                    gaps += f", seq restarts {c.seq_restarts}"
            else:
                gaps = "no seq"
            lines.append(f"{key:<{width}}  {c.samples:7d} samples{rate}, {gaps}")
        return lines
