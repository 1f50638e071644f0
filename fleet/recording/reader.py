"""Reads a recording (see fleet/recording/__init__.py); tolerates one truncated last line."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from fleet.recording import FORMAT_NAME
from fleet.recording.sequence import SequenceTracker


class RecordingError(Exception):
    """The file is missing, empty, not a recording, or corrupt before its last line."""


@dataclass
class Recording:
    path: Path
    header: dict
    samples: list[dict] = field(default_factory=list)   # {"key", "recv_wall_s", "payload"}
    truncated_last_line: bool = False                   # a partial last line was skipped

    def payloads(self, key: str) -> list:
        """Payloads of `key` in file order (receive order)."""
        return [s["payload"] for s in self.samples if s["key"] == key]

    def keys(self) -> list[str]:
        return sorted({s["key"] for s in self.samples})

    def sequences(self) -> SequenceTracker:
        """Samples and seq gaps per key, recounted from the file."""
        tracker = SequenceTracker()
        for s in self.samples:
            payload = s["payload"]
            tracker.add(s["key"], payload.get("seq") if isinstance(payload, dict) else None)
        return tracker


def _parse_header(path: Path, line: str) -> dict:
    try:
        header = json.loads(line)
    except ValueError:
        header = None
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise RecordingError(f"{path} is not a recording (its first line is not a "
                             f'{{"format": "{FORMAT_NAME}", ...}} header)')
    return header


def _parse_sample(line: str) -> dict | None:
    try:
        sample = json.loads(line)
    except ValueError:
        return None
    if (not isinstance(sample, dict) or not isinstance(sample.get("key"), str)
            or not isinstance(sample.get("recv_wall_s"), (int, float)) or "payload" not in sample):
        return None
    return sample


def read_file_bytes(path: Path) -> bytes:
    """The bytes of a recording or log file; RecordingError naming the file if it cannot be read."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise RecordingError(f"{path}: no such file") from None
    except OSError as exc:
        raise RecordingError(f"cannot read {path}: {exc.strerror or exc}") from None


def read_recording(path) -> Recording:
    """The whole recording; RecordingError (message names the file and line) otherwise."""
    path = Path(path)
    data = read_file_bytes(path)
    if not data.strip():
        raise RecordingError(f"{path} is empty")
    text = data.decode("utf-8", errors="replace")
    ends_with_newline = text.endswith("\n")
    lines = text.split("\n")
    if ends_with_newline:
        lines.pop()
    recording = Recording(path=path, header=_parse_header(path, lines[0]))
    for number, line in enumerate(lines[1:], start=2):
        sample = _parse_sample(line)
        if sample is not None:
            recording.samples.append(sample)
            continue
        if number == len(lines) and not ends_with_newline:
            recording.truncated_last_line = True   # a crash mid-write: the reader's one tolerance
            break
        raise RecordingError(f"{path}, line {number}: not a recording sample "
                             f"({line[:60]!r})")
    return recording
