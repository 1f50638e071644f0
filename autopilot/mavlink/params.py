"""ParamStore: the autopilot's one parameter table.

Every subsystem declares its parameters as a tuple of ParamDef in its own module;
PARAM_SOURCES lists them ("module:ATTRIBUTE"), gather_param_defs() collects them (one
definition per name, duplicates are an error), and the same table serves PARAM_VALUE, PARAM_SET validation, airframe defaults
(`overrides`), persistence and docs/parameters.md.

Values are stored as MAVLink carries them: REAL32 parameters rounded to float32 (so the
value echoed in PARAM_VALUE is bit-for-bit what is stored and what range checks saw), INT32
parameters as Python ints.

`python -m autopilot.mavlink.params --markdown` prints the table as Markdown.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import math
import numbers
import os
import struct
import sys
from pathlib import Path
from types import ModuleType
from typing import Callable, Iterable, Mapping, NamedTuple, Sequence

from autopilot.mavlink.param_storage import (
    ParamFileError, load_param_file, remove_stale_temp_files, save_param_file,
)
from autopilot.param_def import ParamDef

# The tuples of ParamDef that form the autopilot's table ("module:attribute"); the app builds
# its ParamStore from all_param_defs() and docs/parameters.md is generated from the same list.
PARAM_SOURCES: tuple[str, ...] = (
    "autopilot.control.params:CONTROL_PARAMS",       # control cascade
    "autopilot.estimator.params:ESTIMATOR_PARAMS",   # estimator
    "autopilot.commander.params:PARAMS",             # commander, navigator, land detector
    "autopilot.battery:PARAMS",
    "autopilot.mavlink.link_params:PARAMS",
)

# INT32 parameters travel bytewise in PARAM_VALUE's float field (PX4's encoding). Int32 bit
# patterns outside this range are float32 signalling NaNs, which float conversions on the way
# (pymavlink unpacks to a Python float) silently alter, so int parameters must stay inside it.
INT_PARAM_MIN = -4194304       # 0xFFC00000
INT_PARAM_MAX = 2139095040     # 0x7F800000

_log = logging.getLogger(__name__)


class ParamSetResult(NamedTuple):
    ok: bool
    value: float          # the value the parameter holds after the call (unchanged if refused)
    reason: str           # why it was refused; when ok, empty (or "applied but not saved: ...")


def float32(value: float) -> float:
    """`value` rounded to the nearest float32, as a Python float. OverflowError if too large."""
    return struct.unpack("<f", struct.pack("<f", value))[0]


def gather_param_defs(sources: Iterable[ModuleType | Iterable[ParamDef]]) -> tuple[ParamDef, ...]:
    """All ParamDef from modules (their PARAMS attribute) or iterables of ParamDef."""
    seen: dict[str, str] = {}
    out: list[ParamDef] = []
    for n, source in enumerate(sources):
        if isinstance(source, ModuleType):
            label = source.__name__
            defs = getattr(source, "PARAMS", None)
            if defs is None:
                raise ValueError(f"module {label} has no PARAMS tuple of ParamDef")
        else:
            label, defs = f"source {n}", source
        for d in defs:
            if not isinstance(d, ParamDef):
                raise TypeError(f"{label}: expected ParamDef, got {d!r}")
            if d.name in seen:
                raise ValueError(f"parameter {d.name} is defined twice: in {seen[d.name]} and in {label}")
            seen[d.name] = label
            out.append(d)
    return tuple(out)


def _load_source(spec: str) -> tuple[ParamDef, ...]:
    module_name, _, attribute = spec.partition(":")
    defs = getattr(importlib.import_module(module_name), attribute or "PARAMS", None)
    if defs is None:
        raise ValueError(f"parameter source {spec}: {module_name} has no {attribute or 'PARAMS'}")
    return tuple(defs)


def all_param_defs(sources: Sequence[str] = PARAM_SOURCES) -> tuple[ParamDef, ...]:
    """The autopilot's whole table, from PARAM_SOURCES (a duplicate name raises, naming both)."""
    seen: dict[str, str] = {}
    out: list[ParamDef] = []
    for spec in sources:
        defs = _load_source(spec)
        for d in defs:
            if d.name in seen:
                raise ValueError(f"parameter {d.name} is defined twice: in {seen[d.name]} and in {spec}")
            seen[d.name] = spec
        out.extend(defs)
    return gather_param_defs([out])


def _check_definition(d: ParamDef) -> None:
    if not all(math.isfinite(x) for x in (d.default, d.minimum, d.maximum)):
        raise ValueError(f"parameter {d.name}: default and range must be finite")
    if d.is_int:
        for x in (d.default, d.minimum, d.maximum):
            if not float(x).is_integer():
                raise ValueError(f"integer parameter {d.name}: {x} is not an integer")
        if d.minimum < INT_PARAM_MIN or d.maximum > INT_PARAM_MAX:
            raise ValueError(
                f"integer parameter {d.name}: range [{d.minimum}, {d.maximum}] exceeds "
                f"[{INT_PARAM_MIN}, {INT_PARAM_MAX}], which PARAM_VALUE's bytewise encoding carries intact"
            )
    else:
        float32(d.maximum), float32(d.minimum)  # raises OverflowError beyond float32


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
            _check_definition(d)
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
        if not self._path.exists():
            return
        broken = self._path.with_name(self._path.name + ".broken")
        try:
            os.replace(self._path, broken)
        except OSError as exc:
            self._report(f"could not move broken parameter file aside: {exc}")
            return
        self._report(f"broken parameter file kept as {broken}")

    def _report(self, problem: str) -> None:
        _log.warning("%s", problem)
        self.load_problems.append(problem)


# ----- docs ------------------------------------------------------------------------------
def _format_number(d: ParamDef, x: float) -> str:
    return str(int(x)) if d.is_int else f"{x:g}"


def markdown_table(defs: Iterable[ParamDef]) -> str:
    """docs/parameters.md: every parameter with type, default, range, unit and description."""
    rows = sorted(defs, key=lambda d: d.name)
    lines = [
        "# Parameters",
        "",
        "Generated by `python -m autopilot.mavlink.params --markdown` from the parameter table",
        "(the ParamDef tuples listed in `autopilot.mavlink.params.PARAM_SOURCES`);",
        "do not edit by hand. INT32 parameters travel bytewise in PARAM_VALUE's float field, as in",
        "PX4. Values set by a ground station persist per instance (see docs/mavlink.md).",
        "",
        "| name | type | default | min | max | unit | description |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in rows:
        kind = "INT32" if d.is_int else "REAL32"
        desc = d.description.replace("|", "\\|").replace("\n", " ")
        lines.append(
            f"| {d.name} | {kind} | {_format_number(d, d.default)} | {_format_number(d, d.minimum)} | "
            f"{_format_number(d, d.maximum)} | {d.unit or '-'} | {desc} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m autopilot.mavlink.params", description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", action="store_true", help="print the parameter table as Markdown")
    args = parser.parse_args(argv)
    if not args.markdown:
        parser.print_help()
        return 2
    sys.stdout.write(markdown_table(all_param_defs()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
