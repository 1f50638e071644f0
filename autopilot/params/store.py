"""ParamStore: the autopilot's one parameter table (the definitions: definitions.py).

Values are stored as MAVLink carries them: REAL32 parameters rounded to float32 (so the
value echoed in PARAM_VALUE is bit-for-bit what is stored and what range checks saw), INT32
parameters as Python ints. Values set by a ground station persist per instance (storage.py).
"""
from __future__ import annotations

import logging
import math
import numbers
import os
from pathlib import Path
from typing import Callable, Iterable, Mapping, NamedTuple

from autopilot.params.definitions import ParamDef, check_definition, float32, gather_param_defs
from autopilot.params.storage import ParamFileError, load_param_file, save_param_file
from autopilot.state_file import remove_stale_temp_files, set_aside

_log = logging.getLogger("autopilot.mavlink.params")   # the name log lines have always carried


class ParamSetResult(NamedTuple):
    ok: bool
    value: float          # the value the parameter holds after the call (unchanged if refused)
    reason: str           # why it was refused; when ok, empty (or "applied but not saved: ...")


class ParamStore:
    """The parameter table of one autopilot instance.

    defs:      ParamDef of every parameter (see gather_param_defs)
    path:      JSON file for persistence (None: nothing is stored)
    overrides: name -> value replacing the default (airframe defaults); checked like a PARAM_SET
    Stored values (user-set, differing from the default) override defaults on load.
    """

    def __init__(
        self,
        defs: Iterable[ParamDef],
        path: str | os.PathLike | None = None,
        overrides: Mapping[str, float] | None = None,
    ) -> None:
        ordered = sorted(gather_param_defs([list(defs)]), key=lambda d: d.name)
        for d in ordered:
            check_definition(d)
        self._defs: tuple[ParamDef, ...] = tuple(ordered)
        self._index: dict[str, int] = {d.name: i for i, d in enumerate(self._defs)}
        self._defaults: list[float] = [self._stored_form(d, d.default) for d in self._defs]
        self._path = Path(path) if path is not None else None
        self._subscribers: list[Callable[[str, float], None]] = []
        self.load_problems: list[str] = []
        self.dirty = False
        for name, value in (overrides or {}).items():
            i = self._index.get(name)
            if i is None:
                raise ValueError(f"override for unknown parameter {name!r}")
            ok, stored, reason = self._validated(self._defs[i], value)
            if not ok:
                raise ValueError(f"override {name}={value!r} refused: {reason}")
            self._defaults[i] = stored
        self._values: list[float] = list(self._defaults)
        if self._path is not None:
            self._load()

    # ----- table -------------------------------------------------------------------------
    @property
    def count(self) -> int:
        return len(self._defs)

    @property
    def path(self) -> Path | None:
        return self._path

    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self._defs)

    def definitions(self) -> tuple[ParamDef, ...]:
        return self._defs

    def definition(self, name: str) -> ParamDef:
        return self._defs[self._index[name]]

    def index_of(self, name: str) -> int | None:
        return self._index.get(name)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __len__(self) -> int:
        return len(self._defs)

    # ----- values ------------------------------------------------------------------------
    def get(self, name: str) -> float:
        """Current value (an int for integer parameters). KeyError names the parameter."""
        try:
            return self._values[self._index[name]]
        except KeyError:
            raise KeyError(f"unknown parameter {name!r}") from None

    __getitem__ = get

    def value_at(self, index: int) -> float:
        return self._values[index]

    def default(self, name: str) -> float:
        return self._defaults[self._index[name]]

    def as_dict(self) -> dict[str, float]:
        return {d.name: v for d, v in zip(self._defs, self._values)}

    def non_default_values(self) -> dict[str, float]:
        return {d.name: v for d, v, dv in zip(self._defs, self._values, self._defaults) if v != dv}

    def subscribe(self, fn: Callable[[str, float], None]) -> None:
        """fn(name, new_value) after every change that took effect."""
        self._subscribers.append(fn)

    def set(self, name: str, value: float, *, persist: bool = True) -> ParamSetResult:
        """Set a parameter after type and range checks; refusals leave the value unchanged.

        persist=True saves the file immediately; persist=False marks the store dirty for a
        later save_if_dirty() (the MAVLink interface batches a poll's PARAM_SETs that way).
        """
        i = self._index.get(name)
        if i is None:
            return ParamSetResult(False, math.nan, f"unknown parameter {name!r}")
        d = self._defs[i]
        ok, stored, reason = self._validated(d, value)
        if not ok:
            return ParamSetResult(False, self._values[i], reason)
        if stored != self._values[i]:
            self._values[i] = stored
            self.dirty = True
            for fn in tuple(self._subscribers):
                try:
                    fn(name, stored)
                except Exception:  # a faulty listener must not undo or block the change
                    _log.exception("parameter listener %r failed on %s=%r", fn, name, stored)
        if persist:
            problem = self.save_if_dirty()
            if problem:
                return ParamSetResult(True, stored, f"applied but not saved: {problem}")
        return ParamSetResult(True, stored, "")

    # ----- persistence -------------------------------------------------------------------
    def save(self) -> None:
        """Write non-default values atomically. ParamFileError if the file cannot be written."""
        if self._path is None:
            self.dirty = False
            return
        save_param_file(self._path, self.non_default_values())
        self.dirty = False

    def save_if_dirty(self) -> str | None:
        """Save if anything changed; returns the problem in words if the write failed."""
        if not self.dirty:
            return None
        try:
            self.save()
        except ParamFileError as exc:
            _log.error("%s", exc)
            return str(exc)
        return None

    # ----- internals ---------------------------------------------------------------------
    @staticmethod
    def _stored_form(d: ParamDef, value: float) -> float:
        return int(value) if d.is_int else float32(value)

    def _validated(self, d: ParamDef, value: object) -> tuple[bool, float, str]:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return False, math.nan, f"{d.name}: value {value!r} is not a number"
        value = float(value)
        if not math.isfinite(value):
            return False, math.nan, f"{d.name}: value {value} is not finite"
        if d.is_int:
            if not float(value).is_integer():
                return False, math.nan, f"{d.name} is an integer parameter, {value} is not an integer"
            stored = int(value)
            lo, hi = int(d.minimum), int(d.maximum)
        else:
            try:
                stored = float32(value)
            except OverflowError:
                return False, math.nan, f"{d.name}: {value} does not fit a 32-bit float"
            lo, hi = float32(d.minimum), float32(d.maximum)
        if not lo <= stored <= hi:
            unit = f" {d.unit}" if d.unit and d.unit != "enum" else ""
            return False, math.nan, f"{d.name}: {value:g} is outside [{d.minimum:g}, {d.maximum:g}]{unit}"
        return True, stored, ""

    def _load(self) -> None:
        assert self._path is not None
        remove_stale_temp_files(self._path)   # left by a writer killed mid-save; never the real file
        loaded = load_param_file(self._path)
        if loaded.problem is not None:
            self._report(loaded.problem)
            if not loaded.values:
                self._set_aside_broken_file()
        for name, value in loaded.values.items():
            i = self._index.get(name)
            if i is None:
                self._report(f"parameter file {self._path}: unknown parameter {name} ignored")
                continue
            ok, stored, reason = self._validated(self._defs[i], value)
            if not ok:
                self._report(f"parameter file {self._path}: {reason}; default kept")
                continue
            self._values[i] = stored

    def _set_aside_broken_file(self) -> None:
        assert self._path is not None
        try:
            broken = set_aside(self._path)
        except OSError as exc:
            self._report(f"could not move broken parameter file aside: {exc}")
            return
        if broken is not None:
            self._report(f"broken parameter file kept as {broken}")

    def _report(self, problem: str) -> None:
        _log.warning("%s", problem)
        self.load_problems.append(problem)
