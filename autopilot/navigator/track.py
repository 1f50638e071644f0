"""What the tasks hand on to each other: the fixed target, the moving target and the yaw to hold.

A hold after a takeoff holds the takeoff point, a reposition keeps the altitude held, a Return
lands where it returned: one Track, shared by every task of a navigator. Local NED, m, rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


def _nan3() -> list[float]:
    return [math.nan, math.nan, math.nan]


@dataclass
class Track:
    target: list[float] = field(default_factory=_nan3)   # hold / final target, NED m
    carrot: list[float] = field(default_factory=_nan3)   # moving target, NED m
    yaw_rad: float = math.nan
