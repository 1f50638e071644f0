"""MAVLink telemetry log (.tlog) writer, the format QGroundControl and MAVProxy write.

A .tlog is a plain concatenation of records, each an 8-byte big-endian unsigned count of
microseconds since the Unix epoch followed by one raw MAVLink frame (v1 or v2, as sent or
received), with no file header. pymavlink's `mavutil.mavlink_connection(path)`, mavlogdump.py
and MAVExplorer read it.

The writer is built for the flight loop: `write` appends to an in-memory buffer (no system call
per frame); the buffer goes to the file when FLUSH_PERIOD_S of the writer's clock have passed
since the last flush (checked at each `write` and `maybe_flush`) or when it holds
BUFFER_LIMIT_BYTES, so a crash loses at most the last half second of a busy link. A failed
write (disk full, file gone) is logged once and disables the writer; it never raises.
"""
from __future__ import annotations

import logging
import re
import struct
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

FLUSH_PERIOD_S = 0.5                 # writer-clock seconds between flushes of a busy writer
BUFFER_LIMIT_BYTES = 1 << 20         # a flush happens earlier once the buffer holds this much
TIMESTAMP_BYTES = 8                  # big-endian uint64 microseconds since the Unix epoch
MAX_TIMESTAMP_US = (1 << 64) - 1
MAX_NAME_SUFFIX = 9999               # tlog_path tries -2 .. -MAX_NAME_SUFFIX before giving up
_TIMESTAMP = struct.Struct(">Q")
_UNSAFE_NAME_CHARS = re.compile(r"[^A-Za-z0-9_.]+")

_log = logging.getLogger(__name__)


class TlogError(Exception):
    """The log file cannot be created; the message names the path and what to do."""


def tlog_path(directory, instance: int, link_name: str, start_unix_s: float) -> Path:
    """`<directory>/autopilot<instance>-<link>-YYYYmmdd-HHMMSS.tlog` (UTC start time); when that
    file exists, the first free one of `...-HHMMSS-2.tlog`, `-3` ... (never an existing file).
    Characters of `link_name` other than letters, digits, '_' and '.' become '_'."""
    directory = Path(directory)
    link = _UNSAFE_NAME_CHARS.sub("_", link_name) or "link"
    stamp = datetime.fromtimestamp(start_unix_s, tz=timezone.utc).strftime("%Y%m%d-%H%M%S")
    stem = f"autopilot{instance}-{link}-{stamp}"
    candidate = directory / f"{stem}.tlog"
    suffix = 2
    while candidate.exists():
        if suffix > MAX_NAME_SUFFIX:
            raise TlogError(f"{directory}: {stem}.tlog and its -2 .. -{MAX_NAME_SUFFIX} variants "
                            f"all exist; clean up the directory or choose another one")
        candidate = directory / f"{stem}-{suffix}.tlog"
        suffix += 1
    return candidate


def _open_error_message(path: Path, exc: OSError) -> str:
    parent = path.parent
    if isinstance(exc, FileExistsError):
        return (f"cannot create {path}: the file exists (a tlog is never overwritten; "
                "pick a new name)")
    if isinstance(exc, FileNotFoundError) or not parent.exists():
        return f"cannot create {path}: directory {parent} does not exist (create it first)"
    if isinstance(exc, NotADirectoryError) or not parent.is_dir():
        return f"cannot create {path}: {parent} is not a directory"
    if isinstance(exc, IsADirectoryError):
        return f"cannot create {path}: it is a directory; give a file name"
    if isinstance(exc, PermissionError):
        return (f"cannot create {path}: permission denied (make {parent} writable or choose "
                f"another directory)")
    return f"cannot create {path}: {exc.strerror or exc}"


class TlogWriter:
    """Appends timestamped MAVLink frames to a new .tlog; `TlogWriter.open(path)`.

    Counters: `records` and `bytes` (file bytes, timestamps included) accepted by `write`;
    `flushes`; `write_errors` (failed file writes: the first disables the writer);
    `dropped_records` (lost to a failed write or offered while disabled or closed);
    `rejected_records` (a timestamp outside uint64 or a frame that is not bytes, skipped).
    """

    def __init__(self, file, path: Path, clock: Callable[[], float] = time.monotonic) -> None:
        self.path = Path(path)
        self._file = file
        self._clock = clock
        self._buffer = bytearray()
        self._buffered_records = 0
        self._last_flush_s = clock()
        self.enabled = True
        self.closed = False
        self.records = 0
        self.bytes = 0
        self.flushes = 0
        self.write_errors = 0
        self.dropped_records = 0
        self.rejected_records = 0

    @classmethod
    def open(cls, path, clock: Callable[[], float] = time.monotonic) -> "TlogWriter":
        """A writer on a new file at `path` (never overwrites; the directory must exist);
        TlogError otherwise."""
        path = Path(path)
        try:
            file = open(path, "xb", buffering=0)
        except OSError as exc:
            raise TlogError(_open_error_message(path, exc)) from None
        return cls(file, path, clock)

    def write(self, timestamp_us: int, frame: bytes) -> None:
        """One record: `timestamp_us` (microseconds since the Unix epoch) and a raw frame.
        Buffered; flushes when FLUSH_PERIOD_S have passed or the buffer is full."""
        if not self.enabled:
            self.dropped_records += 1
            return
        try:
            stamp = _TIMESTAMP.pack(timestamp_us)
            if not isinstance(frame, (bytes, bytearray, memoryview)) or not frame:
                raise TypeError("frame is not a non-empty bytes object")
        except (struct.error, TypeError) as exc:
            if not self.rejected_records:
                _log.warning("tlog %s: record skipped (timestamp %r, frame %s): %s", self.path,
                             timestamp_us, type(frame).__name__, exc)
            self.rejected_records += 1
            return
        buffer = self._buffer
        buffer += stamp
        buffer += frame
        self._buffered_records += 1
        self.records += 1
        self.bytes += TIMESTAMP_BYTES + len(frame)
        if len(buffer) >= BUFFER_LIMIT_BYTES:
            self.flush()
        else:
            self.maybe_flush()

    def maybe_flush(self, now_wall: float | None = None) -> bool:
        """Flush if FLUSH_PERIOD_S have passed since the last flush; `now_wall` is a reading
        of the writer's clock (time.monotonic unless given another), read here when None.
        True when it flushed."""
        if not self.enabled or not self._buffer:
            return False
        now_s = self._clock() if now_wall is None else now_wall
        if now_s - self._last_flush_s < FLUSH_PERIOD_S:
            return False
        self.flush(now_s)
        return True

    def flush(self, now_wall: float | None = None) -> None:
        """Write the buffer to the file now (one write call for the whole buffer)."""
        self._last_flush_s = self._clock() if now_wall is None else now_wall
        if not self.enabled or not self._buffer:
            return
        data = memoryview(self._buffer)
        try:
            while data:
                written = self._file.write(data)
                if not written:
                    raise OSError("the file accepted no bytes")
                data = data[written:]
        except (OSError, ValueError) as exc:   # ValueError: the file object was closed
            data.release()
            self._fail("write", exc)
            return
        data.release()
        self._buffer.clear()
        self._buffered_records = 0
        self.flushes += 1

    def close(self) -> None:
        """Flush and close the file; safe to call again, never raises."""
        if self.closed:
            return
        self.flush()
        self.closed = True
        self.enabled = False
        try:
            self._file.close()
        except OSError as exc:
            if not self.write_errors:
                self._fail("close", exc)

    def _fail(self, action: str, exc: Exception) -> None:
        self.write_errors += 1
        if self.enabled:
            reason = getattr(exc, "strerror", None) or exc
            _log.error("tlog %s: cannot %s (%s); telemetry logging stopped for this file, "
                       "%d buffered records lost", self.path, action, reason,
                       self._buffered_records)
        self.dropped_records += self._buffered_records
        self._buffered_records = 0
        self._buffer.clear()
        self.enabled = False
        if action == "write":
            try:
                self._file.close()
            except OSError:
                pass
            self.closed = True

    def __enter__(self) -> "TlogWriter":
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
