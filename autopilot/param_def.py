"""Definition of one autopilot parameter.

Every subsystem declares its parameters as a tuple of ParamDef in its own module; the parameter
table (autopilot/mavlink/params) gathers them, so one definition serves PARAM_VALUE, PARAM_SET
validation, airframe defaults and the docs.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ParamDef:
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
