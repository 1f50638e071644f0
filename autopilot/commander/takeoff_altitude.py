"""The height a takeoff climbs to, as PX4's navigator picks it (src/modules/navigator/takeoff.cpp
set_takeoff_position, v1.13/v1.14): at least home + MIS_TAKEOFF_ALT ("Using minimum takeoff
altitude: 2.50 m", critical when a lower altitude was asked for by more than 0.1 m, info when none
was given), and never below the vehicle ("Already higher than takeoff altitude", critical).
PX4 measures the minimum from the vehicle's altitude at the command; this stack from home (they
agree on the ground, where a takeoff starts)."""
from __future__ import annotations

import math
from typing import NamedTuple

from autopilot import events as ev

QUIET_BELOW_MINIMUM_M = 0.1   # PX4 takeoff.cpp: "don't complain if difference is smaller than 10cm"


class Notice(NamedTuple):
    severity: int
    text: str


class TakeoffTarget(NamedTuple):
    height_m: float             # above home
    notices: tuple[Notice, ...]


def takeoff_target(requested_m: float, minimum_m: float, current_m: float) -> TakeoffTarget:
    """requested_m: height above home asked for (NaN: none given); minimum_m: MIS_TAKEOFF_ALT;
    current_m: the vehicle's height above home now."""
    notices: list[Notice] = []
    minimum_text = f"Using minimum takeoff altitude: {minimum_m:.2f} m"
    if math.isnan(requested_m):
        height = minimum_m
        notices.append(Notice(ev.INFO, minimum_text))
    elif requested_m < minimum_m:
        height = minimum_m
        if requested_m < minimum_m - QUIET_BELOW_MINIMUM_M:
            notices.append(Notice(ev.CRITICAL, minimum_text))
    else:
        height = requested_m
    if math.isfinite(current_m) and height < current_m:
        height = current_m
        notices.append(Notice(ev.CRITICAL, "Already higher than takeoff altitude"))
    return TakeoffTarget(height, tuple(notices))
