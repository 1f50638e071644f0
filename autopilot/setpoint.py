"""What FlightCore.control flies this iteration: a position/velocity/yaw setpoint in local NED.

The commander and navigator build one of these per iteration (or keep one and update it);
FlightCore reads it and never keeps a reference to its arrays.

Axes are independent:
- ``pos_ned_m[i]`` finite: position control on that axis, ``vel_ned_m_s[i]`` is added as a
  velocity feed-forward (NaN feed-forward counts as 0).
- ``pos_ned_m[i]`` NaN: velocity control on that axis with ``vel_ned_m_s[i]`` as the setpoint
  (NaN velocity counts as 0, i.e. stop on that axis).
- ``acc_ned_m_s2[i]`` finite: an acceleration feed-forward added to the acceleration the velocity
  PID asks for on that axis (PX4 PositionControl: _acc_sp = feed-forward + PID); NaN: none.
Horizontal north/east are controlled together (both finite or both NaN); a setpoint with
exactly one of them NaN is refused by ``validate``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _nan3() -> np.ndarray:
    return np.full(3, np.nan)


@dataclass
class Setpoint:
    pos_ned_m: np.ndarray = field(default_factory=_nan3)      # local NED, m; NaN = not controlled
    vel_ned_m_s: np.ndarray = field(default_factory=_nan3)    # local NED, m/s; feed-forward or setpoint
    acc_ned_m_s2: np.ndarray = field(default_factory=_nan3)   # local NED, m/s^2; feed-forward, NaN = none
    yaw_rad: float = math.nan            # heading setpoint (rad from north, NED); NaN = hold current yaw
    max_climb_m_s: float = math.nan      # upward speed limit, m/s (>0); NaN = MPC_Z_VEL_MAX_UP
    max_descent_m_s: float = math.nan    # downward speed limit, m/s (>0); NaN = MPC_Z_VEL_MAX_DN
    max_speed_xy_m_s: float = math.nan   # horizontal speed limit, m/s (>0); NaN = MPC_XY_VEL_MAX
    idle: bool = False                   # armed on the ground: motors at idle, no control

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Check shapes and values; raise ValueError naming the bad field."""
        for name in ("pos_ned_m", "vel_ned_m_s", "acc_ned_m_s2"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,):
                raise ValueError(f"Setpoint.{name} must have shape (3,), got {value.shape}")
            if np.any(np.isinf(value)):
                raise ValueError(f"Setpoint.{name} must be finite or NaN, got {value}")
            setattr(self, name, value)
        if math.isnan(self.pos_ned_m[0]) != math.isnan(self.pos_ned_m[1]):
            raise ValueError(
                f"Setpoint.pos_ned_m north and east must be both set or both NaN, got {self.pos_ned_m}"
            )
        if math.isinf(self.yaw_rad):
            raise ValueError(f"Setpoint.yaw_rad must be finite or NaN, got {self.yaw_rad}")
        for name in ("max_climb_m_s", "max_descent_m_s", "max_speed_xy_m_s"):
            value = float(getattr(self, name))
            if not (math.isnan(value) or (math.isfinite(value) and value > 0.0)):
                raise ValueError(f"Setpoint.{name} must be > 0 or NaN, got {value}")
            setattr(self, name, value)

    @classmethod
    def hold(cls, pos_ned_m, yaw_rad: float = math.nan) -> "Setpoint":
        """Hold a position (NED, m) and heading."""
        return cls(pos_ned_m=np.array(pos_ned_m, dtype=float), vel_ned_m_s=np.zeros(3), yaw_rad=yaw_rad)

    @classmethod
    def on_ground_idle(cls) -> "Setpoint":
        """Armed on the ground: motors spin at idle, controllers do nothing."""
        return cls(idle=True)
