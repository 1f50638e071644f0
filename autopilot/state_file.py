"""One instance's state files (parameters, plans): versioned JSON documents replaced atomically.

write_atomically writes a temporary file in the same directory, flushes and fsyncs it, then
os.replace()s it over the old one and fsyncs the directory: a crash at any instant leaves either
the old complete file or the new complete file, never a mix. A writer killed mid-write leaves at
most a temporary file (`.<name>.<random>.tmp`), which remove_stale_temp_files deletes on the
next start. read_document never raises on a bad file: it returns the problem in words, so the
owner reports it and starts from its defaults.
"""
from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Document:
    body: dict | None = None     # the document's fields besides format and version; None: no usable file
    problem: str | None = None   # None when the file was absent or read cleanly


def encode_document(format_name: str, version: int, body: dict) -> bytes:
    """The JSON text of a document: {"format": ..., "version": ..., **body}."""
    doc = {"format": format_name, "version": version, **body}
    return (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode("utf-8")


def read_document(path: str | os.PathLike, format_name: str, version: int, what: str) -> Document:
    """The document at `path` if it is a `format_name` file of `version`; an absent file is
    not a problem, anything else that is not such a document is. `what` names the file in the
    problem ("parameter file", "plan file")."""
    source = Path(path)
    try:
        raw = source.read_bytes()
    except FileNotFoundError:
        return Document()
    except OSError as exc:
        return Document(problem=f"cannot read {what} {source}: {exc}")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        return Document(problem=f"{what} {source} is not valid JSON ({exc})")
    if not isinstance(doc, dict) or doc.get("format") != format_name:
        return Document(problem=f"{what} {source} is not a {format_name} file")
    if doc.get("version") != version:
        return Document(problem=f"{what} {source} has version {doc.get('version')!r}, this build reads "
                                f"version {version}")
    return Document(body={k: v for k, v in doc.items() if k not in ("format", "version")})


def _fsync_directory(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return  # not every platform can open a directory; the rename itself is still atomic
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomically(path: str | os.PathLike, payload: bytes) -> None:
    """Replace `path` by `payload` (creating its directory); OSError if that is impossible, in
    which case the old file, if any, is untouched and no temporary file is left."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=temp_file_prefix(target), suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as tmp:
            tmp.write(payload)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.replace(tmp_name, target)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except OSError:
            pass
        raise
    _fsync_directory(target.parent)


def temp_file_prefix(path: str | os.PathLike) -> str:
    return f".{Path(path).name}."


def remove_stale_temp_files(path: str | os.PathLike) -> int:
    """Delete temporary files a crashed writer of `path` left behind; returns how many."""
    target = Path(path)
    prefix = temp_file_prefix(target)
    removed = 0
    try:
        candidates = list(target.parent.iterdir())
    except OSError:
        return 0
    for p in candidates:
        if p.name.startswith(prefix) and p.name.endswith(".tmp"):
            try:
                p.unlink()
                removed += 1
            except OSError:
                pass
    return removed


def set_aside(path: str | os.PathLike) -> Path | None:
    """Rename an unreadable file to `<name>.broken` (kept for a look, out of the way of the next
    save); None if there is no such file. OSError if the rename fails."""
    source = Path(path)
    if not source.exists():
        return None
    broken = source.with_name(source.name + ".broken")
    os.replace(source, broken)
    return broken
