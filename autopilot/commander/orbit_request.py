"""What a MAV_CMD_DO_ORBIT asks for, resolved as PX4's FlightTaskOrbit::applyCommandParameters
does (src/modules/flight_mode_manager/tasks/Orbit/FlightTaskOrbit.cpp), or why it is refused.

- radius (param1): its sign is the direction (+ clockwise); NaN keeps the orbit's radius and
  direction. PX4 starts a new orbit with NaN at its 1 m minimum; here a new orbit needs a radius.
  Outside [1 m, MC_ORBIT_RAD_MAX]: refused, "Orbit radius limit exceeded" (PX4's words).
- speed (param2): tangential, m/s; NaN keeps the orbit's (a new one: 1 m/s, PX4's default); a
  negative speed reverses the direction (PX4 multiplies it by the radius' sign). Clipped to
  +-10 m/s and to sqrt(2 m/s^2 r) (PX4 _sanitizeParams), with a notice when lowered.
- yaw behaviour (param3): ORBIT_YAW_BEHAVIOUR 0..4; 5 (UNCHANGED) or NaN keeps the orbit's (a
  new orbit: MC_ORBIT_YAW_MOD).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from autopilot import events as ev
from autopilot.commander.takeoff_altitude import Notice
from autopilot.navigator.orbit import (
    DEFAULT_SPEED_M_S, RADIUS_MIN_M, YAW_BEHAVIOUR_NAMES, YAW_UNCHANGED, OrbitShape, sanitize,
)


class OrbitResolution(NamedTuple):
    shape: OrbitShape | None    # None: refused
    refusal: str                # why, when refused
    notices: tuple[Notice, ...]


def _refused(text: str) -> OrbitResolution:
    return OrbitResolution(None, text, ())


def resolve_orbit(current: OrbitShape | None, radius_m: float, speed_m_s: float, yaw_behaviour: float,
                  radius_max_m: float, default_yaw_behaviour: int) -> OrbitResolution:
    """current: the orbit flown (None: a new orbit). NaN arguments keep / default as above."""
    radius_m, speed_m_s, yaw_behaviour = float(radius_m), float(speed_m_s), float(yaw_behaviour)
    for name, value in (("radius", radius_m), ("speed", speed_m_s), ("yaw behaviour", yaw_behaviour)):
        if math.isinf(value):
            return _refused(f"Orbit denied: {name} {value} is not finite")
    if math.isnan(radius_m):
        if current is None:
            return _refused("Orbit denied: no radius given")
        radius, clockwise = current.radius_m, current.speed_m_s >= 0.0
    else:
        radius, clockwise = abs(radius_m), radius_m > 0.0
        if not RADIUS_MIN_M <= radius <= radius_max_m:
            return _refused(f"Orbit radius limit exceeded: {radius:g} m not in {RADIUS_MIN_M:g}..{radius_max_m:g} m")
    if math.isnan(speed_m_s):
        speed_m_s = abs(current.speed_m_s) if current is not None else DEFAULT_SPEED_M_S
    behaviour = _yaw_behaviour(current, yaw_behaviour, default_yaw_behaviour)
    if behaviour is None:
        return _refused(f"Orbit denied: yaw behaviour {yaw_behaviour:g} is not an ORBIT_YAW_BEHAVIOUR")
    asked = speed_m_s if clockwise else -speed_m_s
    radius, speed = sanitize(radius, asked, radius_max_m)
    notices = ()
    if abs(speed) < abs(asked) - 1e-6:
        notices = (Notice(ev.WARNING, f"Orbit speed limited to {abs(speed):.1f} m/s at {radius:g} m"),)
    return OrbitResolution(OrbitShape(radius, speed, behaviour), "", notices)


def _yaw_behaviour(current: OrbitShape | None, requested: float, default: int) -> int | None:
    if math.isnan(requested) or requested == YAW_UNCHANGED:
        return current.yaw_behaviour if current is not None else int(default)
    if not float(requested).is_integer() or int(requested) not in YAW_BEHAVIOUR_NAMES:
        return None
    return int(requested)


def describe(shape: OrbitShape) -> str:
    """A short STATUSTEXT line: '10 m, 3.0 m/s cw, face centre'."""
    direction = "cw" if shape.speed_m_s >= 0.0 else "ccw"
    return f"{shape.radius_m:g} m, {abs(shape.speed_m_s):.1f} m/s {direction}, {YAW_BEHAVIOUR_NAMES[shape.yaw_behaviour]}"
