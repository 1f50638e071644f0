"""Persistence of one instance's parameter values.

The file is JSON: {"format": "mavsitl-params", "version": 1, "params": {NAME: value}}, replaced
atomically (autopilot/state_file.py: a crash at any instant leaves either the old complete file
or the new complete file, never a mix). load_param_file never raises on a bad file: it returns
the problem in words and no values, so the caller reports it and runs on defaults.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Mapping

from autopilot.state_file import encode_document, read_document, remove_stale_temp_files, write_atomically

FORMAT_NAME = "mavsitl-params"
FORMAT_VERSION = 1

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "LoadedParams", "ParamFileError", "load_param_file",
           "remove_stale_temp_files", "save_param_file"]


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
    return encode_document(FORMAT_NAME, FORMAT_VERSION, {"params": dict(sorted(values.items()))})


def save_param_file(path: str | os.PathLike, values: Mapping[str, float]) -> None:
    """Atomically replace `path` with `values`. Raises ParamFileError on I/O failure."""
    payload = _encode(values)
    try:
        write_atomically(path, payload)
    except OSError as exc:
        raise ParamFileError(f"cannot write parameter file {path}: {exc}") from exc


def load_param_file(path: str | os.PathLike) -> LoadedParams:
    """Values stored at `path`; an absent file is not a problem, a broken one is reported."""
    doc = read_document(path, FORMAT_NAME, FORMAT_VERSION, "parameter file")
    if doc.problem is not None:
        return LoadedParams(problem=f"{doc.problem}; using defaults")
    if doc.body is None:
        return LoadedParams()
    params = doc.body.get("params")
    if not isinstance(params, dict):
        return LoadedParams(problem=f"parameter file {path} has no 'params' table; using defaults")
    values: dict[str, float] = {}
    bad: list[str] = []
    for name, value in params.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            bad.append(name)
        else:
            values[name] = float(value)
    problem = None
    if bad:
        problem = f"parameter file {path}: ignored non-numeric values for {', '.join(sorted(bad))}"
    return LoadedParams(values=values, problem=problem)
