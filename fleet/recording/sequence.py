"""Per-key accounting of what a recorder received: samples, `seq` gaps (samples lost between
publisher and recorder) and malformed payloads by kind."""

from __future__ import annotations

from dataclasses import dataclass, field

# kinds of malformed payload (fleet/recording/writer.py decides which), in summary order
AS_TEXT = "as_text"          # not UTF-8, not JSON, or nested too deep: kept as a JSON string
NOT_OBJECT = "not_object"    # JSON, but not an object: kept verbatim
OVERSIZE = "oversize"        # larger than the writer's limit: not kept, its size recorded
UNREADABLE = "unreadable"    # Zenoh could not hand over the payload bytes: not kept
MALFORMED_KINDS = (AS_TEXT, NOT_OBJECT, OVERSIZE, UNREADABLE)
MALFORMED_LABELS = {AS_TEXT: "kept as text", NOT_OBJECT: "not an object",
                    OVERSIZE: "oversize", UNREADABLE: "unreadable"}


@dataclass
class KeyCounts:
    """What one key delivered: samples, how many its `seq` says were missed, restarts."""
    samples: int = 0
    with_seq: int = 0          # samples that carried an integer `seq`
    dropped: int = 0           # seq numbers skipped between consecutive samples
    seq_restarts: int = 0      # seq went backwards or repeated (publisher restarted)
    last_seq: int | None = None
    malformed: dict[str, int] = field(default_factory=dict)   # kind (MALFORMED_KINDS) -> samples

    def as_dict(self) -> dict:
        """The counts as a JSON-ready object (the recording's summary line)."""
        return {"samples": self.samples, "with_seq": self.with_seq, "dropped": self.dropped,
                "seq_restarts": self.seq_restarts, "malformed": dict(self.malformed)}


class SequenceTracker:
    """Counts samples per key and the gaps in their `seq` (0, 1, 2 ... per publisher)."""

    def __init__(self) -> None:
        self.keys: dict[str, KeyCounts] = {}

    def add(self, key: str, seq, malformed: str | None = None) -> None:
        """One sample of `key`; seq its payload's `seq` (None: none); malformed its kind when
        the payload was not a JSON object (MALFORMED_KINDS)."""
        counts = self.keys.get(key)
        if counts is None:
            counts = self.keys[key] = KeyCounts()
        counts.samples += 1
        if malformed is not None:
            counts.malformed[malformed] = counts.malformed.get(malformed, 0) + 1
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

    def total_malformed(self, kind: str | None = None) -> int:
        """Malformed samples of one kind over all keys (None: of every kind)."""
        kinds = MALFORMED_KINDS if kind is None else (kind,)
        return sum(c.malformed.get(k, 0) for c in self.keys.values() for k in kinds)

    def summary_lines(self, elapsed_s: float | None = None) -> list[str]:
        """One line per key, sorted: samples, rate over elapsed_s, dropped (or no seq), and the
        malformed payloads by kind when there were any."""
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
            bad = ", ".join(f"{MALFORMED_LABELS[k]} {c.malformed[k]}"
                            for k in MALFORMED_KINDS if c.malformed.get(k))
            lines.append(f"{key:<{width}}  {c.samples:7d} samples{rate}, {gaps}"
                         + (f"; malformed: {bad}" if bad else ""))
        return lines
