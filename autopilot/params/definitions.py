"""The autopilot's parameter definitions: ParamDef, and the table gathered from every owner.

Every subsystem declares its parameters as a tuple of ParamDef in its own module;
PARAM_SOURCES lists them ("module:ATTRIBUTE"), all_param_defs() collects them (one definition
per name, duplicates are an error), so one definition serves PARAM_VALUE, PARAM_SET validation,
airframe defaults (ParamStore's `overrides`), persistence and docs/parameters.md.
"""
from __future__ import annotations

import importlib
import math
import struct
from dataclasses import dataclass
from types import ModuleType
from typing import Iterable, Sequence

# The tuples of ParamDef that form the autopilot's table ("module:attribute"); the app builds
# its ParamStore from all_param_defs() and docs/parameters.md is generated from the same list.
PARAM_SOURCES: tuple[str, ...] = (
    "autopilot.control.params:CONTROL_PARAMS",       # control cascade
    "autopilot.estimator.params:ESTIMATOR_PARAMS",   # estimator
    "autopilot.commander.params:PARAMS",             # commander, navigator, land detector
    "autopilot.commander.manual_params:PARAMS",      # manual control: sticks, their loss, manual modes
    "autopilot.geofence.params:PARAMS",              # geofence and its breach prediction
    "autopilot.battery:PARAMS",
    "autopilot.mavlink.link_params:PARAMS",
    "autopilot.faults.params:PARAMS",                # failure injection (SYS_FAILURE_EN)
)

# INT32 parameters travel bytewise in PARAM_VALUE's float field (PX4's encoding). Int32 bit
# patterns outside this range are float32 signalling NaNs, which float conversions on the way
# (pymavlink unpacks to a Python float) silently alter, so int parameters must stay inside it.
INT_PARAM_MIN = -4194304       # 0xFFC00000
INT_PARAM_MAX = 2139095040     # 0x7F800000


@dataclass(frozen=True)
class ParamDef:
    """Definition of one autopilot parameter (declared by the subsystem that owns it)."""

    name: str            # MAVLink param_id, at most 16 characters; PX4's name where PX4 has one
    default: float
    unit: str            # e.g. "m", "m/s", "rad/s", "s", "" for dimensionless, "enum"
    minimum: float
    maximum: float
    description: str
    is_int: bool = False  # sent as MAV_PARAM_TYPE_INT32 when True, else REAL32

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= 16:
            raise ValueError(f"parameter name {self.name!r} must be 1..16 characters")
        if not self.minimum <= self.default <= self.maximum:
            raise ValueError(
                f"parameter {self.name}: default {self.default} outside [{self.minimum}, {self.maximum}]"
            )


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


def check_definition(d: ParamDef) -> None:
    """Raise unless the table can carry d: finite, an INT32 range inside PARAM_VALUE's bytewise
    encoding, a REAL32 range inside float32."""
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
