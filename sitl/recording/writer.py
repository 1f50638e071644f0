"""Writes a recording (JSON Lines, see sitl/recording/__init__.py) and counts seq gaps.

Lines go through a buffered file that is flushed at least every FLUSH_INTERVAL_S, and each
sample is written as one complete line in one write, so a crash loses at most the last second
and leaves at most one truncated last line, which the reader tolerates and reports.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from sitl.recording import FORMAT_NAME, FORMAT_VERSION
from sitl.recording.sequence import SequenceTracker

FLUSH_INTERVAL_S = 0.5        # wall seconds between flushes (the contract: at most 1 s)
BUFFER_BYTES = 1 << 16        # file buffer; a flush also happens whenever it fills


class RecordingWriteError(Exception):
    """The recording file cannot be created or written; the message names it."""


def _seq_of(payload):
    return payload.get("seq") if isinstance(payload, dict) else None


class RecordingWriter:
    """Appends samples to a new recording file; `with RecordingWriter(path, keys) as w:`."""

    def __init__(self, path: Path, keys: list[str], clock=time.time):
        self.path = Path(path)
        self._clock = clock
        self.sequences = SequenceTracker()
        self.undecodable = 0            # payloads that were not JSON: kept as text
        try:
            self._file = open(self.path, "w", encoding="utf-8", buffering=BUFFER_BYTES)
        except OSError as exc:
            raise RecordingWriteError(f"cannot create {self.path}: {exc.strerror or exc}") from None
        header = {"format": FORMAT_NAME, "version": FORMAT_VERSION,
                  "started_wall_s": clock(), "keys": list(keys)}
        self._write_line(json.dumps(header, separators=(",", ":")))
        self.flush()

    def _write_line(self, line: str) -> None:
        try:
            self._file.write(line + "\n")
        except OSError as exc:
            raise RecordingWriteError(f"cannot write {self.path}: {exc.strerror or exc}") from None

    def write(self, key: str, recv_wall_s: float, payload_bytes: bytes) -> None:
        """One sample as received: the payload verbatim when it is a JSON document, else its
        text as a JSON string (counted in `undecodable`)."""
        try:
            text = payload_bytes.decode("utf-8")
            payload = json.loads(text)
            payload_json = text.strip()
            if "\n" in payload_json or "\r" in payload_json:
                payload_json = json.dumps(payload, separators=(",", ":"))
        except (UnicodeDecodeError, ValueError):
            self.undecodable += 1
            payload = None
            payload_json = json.dumps(payload_bytes.decode("utf-8", errors="replace"))
        self.sequences.add(key, _seq_of(payload))
        self._write_line('{"key":%s,"recv_wall_s":%r,"payload":%s}'
                         % (json.dumps(key), float(recv_wall_s), payload_json))
        now_s = time.monotonic()
        if now_s - self._last_flush_s >= FLUSH_INTERVAL_S:
            self.flush()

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
        finally:
            self._file.close()

    def __enter__(self) -> "RecordingWriter":
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
