"""Writes a recording (JSON Lines, see fleet/recording/__init__.py) and counts seq gaps and
malformed payloads.

Lines go through a buffered file that is flushed at least every FLUSH_INTERVAL_S, and each
sample is written as one complete line in one write, so a crash loses at most the last second
and leaves at most one truncated last line, which the reader tolerates and reports.

Whatever a payload holds, the writer records one line for it and never raises for its content:
- a JSON document nested at most MAX_NESTING_DEPTH deep: verbatim (a non-object counted as
  `not_object`);
- anything else that fits (not UTF-8, not JSON, nested deeper): its text as a JSON string,
  undecodable bytes as U+FFFD, counted as `as_text`;
- more than MAX_PAYLOAD_BYTES: `"payload":null,"oversize_bytes":N`, counted as `oversize`;
- bytes Zenoh could not hand over (None): `"payload":null,"unreadable":true`, `unreadable`.
The recorder's own lines (link events, the closing summary) use keys under RECORDER_KEY_ROOT,
which no Zenoh key can equal ('#' is not allowed in a Zenoh key expression).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from fleet.recording import FORMAT_NAME, FORMAT_VERSION
from fleet.recording.sequence import AS_TEXT, NOT_OBJECT, OVERSIZE, UNREADABLE, SequenceTracker

FLUSH_INTERVAL_S = 0.5        # wall seconds between flushes (the contract: at most 1 s)
BUFFER_BYTES = 1 << 16        # file buffer; a flush also happens whenever it fills
MAX_PAYLOAD_BYTES = 1 << 20   # 1 MiB: the stack's payloads are ~1 kB; larger ones are not kept
MAX_NESTING_DEPTH = 100       # deeper JSON is kept as text, so every reader's json parses the line
RECORDER_KEY_ROOT = "#record"           # the recorder's own lines: f"{RECORDER_KEY_ROOT}/{name}"
LINK_KEY = f"{RECORDER_KEY_ROOT}/link"          # router link lost / back
SUMMARY_KEY = f"{RECORDER_KEY_ROOT}/summary"    # the closing summary, the last line of a clean stop


class RecordingWriteError(Exception):
    """The recording file cannot be created or written; the message names it."""


def _seq_of(payload):
    return payload.get("seq") if isinstance(payload, dict) else None


def _nested_deeper_than(value, limit: int) -> bool:
    """True when lists / objects in value nest more than `limit` levels (iterative)."""
    pending = [(value, 1)]
    while pending:
        item, depth = pending.pop()
        if isinstance(item, (list, dict)):
            if depth > limit:
                return True
            pending.extend((child, depth + 1)
                           for child in (item.values() if isinstance(item, dict) else item))
    return False


def _too_deep(text: str, payload) -> bool:
    # fewer brackets than the limit cannot nest deeper than it: the common case costs two counts
    if text.count("[") + text.count("{") <= MAX_NESTING_DEPTH:
        return False
    return _nested_deeper_than(payload, MAX_NESTING_DEPTH)


def encode_payload(payload_bytes: bytes | None) -> tuple[str, object, str | None]:
    """(the line's text after `"payload":`, the decoded payload or None, malformed kind or None)."""
    if payload_bytes is None:
        return 'null,"unreadable":true', None, UNREADABLE
    if len(payload_bytes) > MAX_PAYLOAD_BYTES:
        return f'null,"oversize_bytes":{len(payload_bytes)}', None, OVERSIZE
    try:
        text = payload_bytes.decode("utf-8")
        payload = json.loads(text)
        if _too_deep(text, payload):
            raise ValueError("nested too deep")
    except (UnicodeDecodeError, ValueError, RecursionError):
        return json.dumps(payload_bytes.decode("utf-8", errors="replace")), None, AS_TEXT
    payload_json = text.strip()
    if "\n" in payload_json or "\r" in payload_json:
        payload_json = json.dumps(payload, separators=(",", ":"))
    return payload_json, payload, (None if isinstance(payload, dict) else NOT_OBJECT)


class RecordingWriter:
    """Appends samples to a new recording file; `with RecordingWriter(path, keys) as w:`."""

    def __init__(self, path: Path, keys: list[str], clock=time.time):
        self.path = Path(path)
        self._clock = clock
        self.sequences = SequenceTracker()
        try:
            self._file = open(self.path, "w", encoding="utf-8", buffering=BUFFER_BYTES)
        except OSError as exc:
            raise RecordingWriteError(f"cannot create {self.path}: {exc.strerror or exc}") from None
        header = {"format": FORMAT_NAME, "version": FORMAT_VERSION,
                  "started_wall_s": clock(), "keys": list(keys)}
        self._write_line(json.dumps(header, separators=(",", ":")))
        self.flush()

    @property
    def undecodable(self) -> int:
        """Payloads kept as text (not UTF-8, not JSON or nested too deep)."""
        return self.sequences.total_malformed(AS_TEXT)

    def _write_line(self, line: str) -> None:
        try:
            self._file.write(line + "\n")
        except OSError as exc:
            raise RecordingWriteError(f"cannot write {self.path}: {exc.strerror or exc}") from None

    def write(self, key: str, recv_wall_s: float, payload_bytes: bytes | None) -> None:
        """One sample as received (module docstring: what is kept of a malformed payload)."""
        payload_json, payload, malformed = encode_payload(payload_bytes)
        self.sequences.add(key, _seq_of(payload), malformed)
        self._write_line('{"key":%s,"recv_wall_s":%r,"payload":%s}'
                         % (json.dumps(key), float(recv_wall_s), payload_json))
        if time.monotonic() - self._last_flush_s >= FLUSH_INTERVAL_S:
            self.flush()

    def write_event(self, key: str, payload: dict) -> None:
        """One of the recorder's own lines (LINK_KEY, SUMMARY_KEY), stamped now, flushed at once;
        not counted among the samples."""
        self._write_line('{"key":%s,"recv_wall_s":%r,"payload":%s}'
                         % (json.dumps(key), float(self._clock()),
                            json.dumps(payload, separators=(",", ":"))))
        self.flush()

    def write_summary(self, elapsed_s: float, reconnects: int, stopped_by: str) -> None:
        """The closing summary line (SUMMARY_KEY): what the recorder printed, per key."""
        tracker = self.sequences
        self.write_event(SUMMARY_KEY, {
            "elapsed_s": round(elapsed_s, 3), "stopped_by": stopped_by,
            "samples": tracker.total_samples, "dropped": tracker.total_dropped,
            "malformed": tracker.total_malformed(), "reconnects": reconnects,
            "keys": {key: counts.as_dict() for key, counts in sorted(tracker.keys.items())}})

    def flush(self) -> None:
        try:
            self._file.flush()
        except OSError as exc:
            raise RecordingWriteError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        self._last_flush_s = time.monotonic()

    def close(self) -> None:
        if self._file.closed:
            return
        try:
            self._file.flush()
        except OSError as exc:
            raise RecordingWriteError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        finally:
            self._file.close()

    def __enter__(self) -> "RecordingWriter":
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
