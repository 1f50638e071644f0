"""Atomic persistence of one instance's parameter values.

The file is JSON: {"format": "mavsitl-params", "version": 1, "params": {NAME: value}}.
save_param_file writes a temporary file in the same directory, flushes and fsyncs it, then
os.replace()s it over the old one and fsyncs the directory: a crash at any instant leaves
either the old complete file or the new complete file, never a mix. load_param_file never
raises on a bad file: it returns the problem in words and no values, so the caller reports
it and runs on defaults.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

FORMAT_NAME = "mavsitl-params"
FORMAT_VERSION = 1


class ParamFileError(OSError):
    """The parameter file could not be written (the old file, if any, is untouched)."""


@dataclass
class LoadedParams:
    values: dict[str, float] = field(default_factory=dict)
    problem: str | None = None      # None when the file was absent or read cleanly


def _encode(values: Mapping[str, float]) -> bytes:
    for name, value in values.items():
        if not isinstance(name, str) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"cannot store parameter {name!r} = {value!r}: need a name and a finite number")
    doc = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "params": dict(sorted(values.items()))}
    return (json.dumps(doc, indent=1) + "\n").encode("utf-8")


def _fsync_directory(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return  # not every platform can open a directory; the rename itself is still atomic
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def save_param_file(path: str | os.PathLike, values: Mapping[str, float]) -> None:
    """Atomically replace `path` with `values`. Raises ParamFileError on I/O failure."""
    target = Path(path)
    payload = _encode(values)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=temp_file_prefix(target), suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise ParamFileError(f"cannot write parameter file {target}: {exc}") from exc
    try:
        with os.fdopen(fd, "wb") as tmp:
            tmp.write(payload)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.replace(tmp_name, target)
    except BaseException as exc:
        try:
            os.unlink(tmp_name)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise ParamFileError(f"cannot write parameter file {target}: {exc}") from exc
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


def load_param_file(path: str | os.PathLike) -> LoadedParams:
    """Values stored at `path`; an absent file is not a problem, a broken one is reported."""
    source = Path(path)
    try:
        raw = source.read_bytes()
    except FileNotFoundError:
        return LoadedParams()
    except OSError as exc:
        return LoadedParams(problem=f"cannot read parameter file {source}: {exc}")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        return LoadedParams(problem=f"parameter file {source} is not valid JSON ({exc}); using defaults")
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        return LoadedParams(problem=f"parameter file {source} is not a {FORMAT_NAME} file; using defaults")
    if doc.get("version") != FORMAT_VERSION:
        return LoadedParams(
            problem=f"parameter file {source} has version {doc.get('version')!r}, "
            f"this build reads version {FORMAT_VERSION}; using defaults"
        )
    params = doc.get("params")
    if not isinstance(params, dict):
        return LoadedParams(problem=f"parameter file {source} has no 'params' table; using defaults")
    values: dict[str, float] = {}
    bad: list[str] = []
    for name, value in params.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            bad.append(name)
        else:
            values[name] = float(value)
    problem = None
    if bad:
        problem = f"parameter file {source}: ignored non-numeric values for {', '.join(sorted(bad))}"
    return LoadedParams(values=values, problem=problem)
