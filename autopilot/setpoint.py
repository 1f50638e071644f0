"""What FlightCore.control flies this iteration: a position/velocity/yaw setpoint in local NED, or
an attitude or body-rate setpoint with a collective thrust (offboard SET_ATTITUDE_TARGET).

The commander and navigator build one of these per iteration (or keep one and update it);
FlightCore reads it and never keeps a reference to its arrays.

Axes are independent:
- ``pos_ned_m[i]`` finite: position control on that axis, ``vel_ned_m_s[i]`` is added as a
  velocity feed-forward (NaN feed-forward counts as 0).
- ``pos_ned_m[i]`` NaN: velocity control on that axis with ``vel_ned_m_s[i]`` as the setpoint
  (NaN velocity counts as 0, i.e. stop on that axis).
- ``acc_ned_m_s2[i]`` is an acceleration feed-forward added to what the velocity controller
  asks for (PX4 PositionControl: acceleration setpoint = feed-forward + velocity PID); NaN = none.
- ``pos_ned_m[i]`` and ``vel_ned_m_s[i]`` NaN with ``acc_ned_m_s2[i]`` finite: acceleration
  control on that axis, the feed-forward alone (no velocity P, I or D term; PX4 PositionControl:
  offboard acceleration).
- ``yawspeed_rad_s`` is a yaw-rate feed-forward about the world z axis added to the attitude
  controller's rate setpoint (PX4 AttitudeControl yawspeed_setpoint); NaN = none. With
  ``yaw_rad`` NaN it turns the vehicle on its own (the yaw is not held then).
- ``q_ned_frd`` finite: fly that attitude with collective ``thrust`` (0..1 of the maximum, along
  the body -z axis), ``yawspeed_rad_s`` as its yaw-rate feed-forward; the position, velocity and
  acceleration fields are not used.
- else ``rate_frd_rad_s`` finite: fly those body rates (FRD, rad/s) with collective ``thrust``.
Horizontal north/east are controlled together (both finite or both NaN); a setpoint with
exactly one of them NaN is refused by ``validate``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


# An attitude setpoint's |q| may differ from 1 by this; it is then normalised, as PX4's
# AttitudeControl::setAttitudeSetpoint (AttitudeControl.hpp) normalises every setpoint. PX4 has no
# bound; this one is ours: a sender's unit quaternion rounded to float32 is within ~1e-7 of unit
# length, so 10 % refuses only a sender that is broken (a zero or unnormalised vector).
UNIT_QUATERNION_TOLERANCE = 0.1


def _nan3() -> np.ndarray:
    return np.full(3, np.nan)


def _nan4() -> np.ndarray:
    return np.full(4, np.nan)


def inner_loop_problem(q_ned_frd, rate_frd_rad_s, thrust: float) -> str | None:
    """What an attitude / body-rate setpoint breaks, starting with the field's name (None: nothing):
    q_ned_frd (4 values) and rate_frd_rad_s (3) each all finite or all NaN (none), q within
    UNIT_QUATERNION_TOLERANCE of unit length, thrust in [0, 1] with either of them, else finite or
    NaN. The one statement of these rules: Setpoint and the offboard setpoint (commander/
    offboard_signal.py) both hold them."""
    for name, values, size in (("q_ned_frd", q_ned_frd, 4), ("rate_frd_rad_s", rate_frd_rad_s, 3)):
        value = np.asarray(values, dtype=float)
        if value.shape != (size,):
            return f"{name} must have shape ({size},), got {value.shape}"
        if not (np.all(np.isfinite(value)) or np.all(np.isnan(value))):
            return f"{name} must be all finite or all NaN, got {value}"
    q = np.asarray(q_ned_frd, dtype=float)
    if not math.isnan(q[0]) and abs(float(np.linalg.norm(q)) - 1.0) > UNIT_QUATERNION_TOLERANCE:
        return f"q_ned_frd must be a unit quaternion, got norm {float(np.linalg.norm(q)):.6f}"
    thrust = float(thrust)
    inner = not (math.isnan(q[0]) and math.isnan(float(np.asarray(rate_frd_rad_s, dtype=float)[0])))
    if inner and not 0.0 <= thrust <= 1.0:
        return f"thrust must be in [0, 1] with an attitude or rate setpoint, got {thrust}"
    if not inner and math.isinf(thrust):
        return f"thrust must be finite or NaN, got {thrust}"
    return None


def normalised(q) -> np.ndarray:
    """q / |q| (all NaN stays all NaN)."""
    q = np.asarray(q, dtype=float)
    return q if math.isnan(q[0]) else q / np.linalg.norm(q)


@dataclass
class Setpoint:
    pos_ned_m: np.ndarray = field(default_factory=_nan3)      # local NED, m; NaN = not controlled
    vel_ned_m_s: np.ndarray = field(default_factory=_nan3)    # local NED, m/s; feed-forward or setpoint
    acc_ned_m_s2: np.ndarray = field(default_factory=_nan3)   # local NED, m/s^2; feed-forward, NaN = none
    yaw_rad: float = math.nan            # heading setpoint (rad from north, NED); NaN = hold current yaw
    yawspeed_rad_s: float = math.nan     # yaw-rate feed-forward, rad/s about NED z (+ clockwise from above); NaN = none
    max_climb_m_s: float = math.nan      # upward speed limit, m/s (>0); NaN = MPC_Z_VEL_MAX_UP
    max_descent_m_s: float = math.nan    # downward speed limit, m/s (>0); NaN = MPC_Z_VEL_MAX_DN
    max_speed_xy_m_s: float = math.nan   # horizontal speed limit, m/s (>0); NaN = MPC_XY_VEL_MAX
    idle: bool = False                   # armed on the ground: motors at idle, no control
    q_ned_frd: np.ndarray = field(default_factory=_nan4)      # attitude setpoint [w, x, y, z] FRD -> NED; NaN = none
    rate_frd_rad_s: np.ndarray = field(default_factory=_nan3)  # body-rate setpoint, FRD rad/s; NaN = none
    thrust: float = math.nan             # collective thrust 0..1 with an attitude or rate setpoint; NaN = none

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
        for name in ("yaw_rad", "yawspeed_rad_s"):
            if math.isinf(getattr(self, name)):
                raise ValueError(f"Setpoint.{name} must be finite or NaN, got {getattr(self, name)}")
        for name in ("max_climb_m_s", "max_descent_m_s", "max_speed_xy_m_s"):
            value = float(getattr(self, name))
            if not (math.isnan(value) or (math.isfinite(value) and value > 0.0)):
                raise ValueError(f"Setpoint.{name} must be > 0 or NaN, got {value}")
            setattr(self, name, value)
        self._validate_inner_loop()

    def _validate_inner_loop(self) -> None:
        """The attitude / body-rate setpoint (inner_loop_problem); q normalised."""
        problem = inner_loop_problem(self.q_ned_frd, self.rate_frd_rad_s, self.thrust)
        if problem is not None:
            raise ValueError(f"Setpoint.{problem}")
        self.q_ned_frd = normalised(self.q_ned_frd)
        self.rate_frd_rad_s = np.asarray(self.rate_frd_rad_s, dtype=float)
        self.thrust = float(self.thrust)

    @property
    def flies_attitude(self) -> bool:
        """An attitude or body-rate setpoint: the position, velocity and acceleration loops do not run."""
        return not (math.isnan(self.q_ned_frd[0]) and math.isnan(self.rate_frd_rad_s[0]))

    @classmethod
    def hold(cls, pos_ned_m, yaw_rad: float = math.nan) -> "Setpoint":
        """Hold a position (NED, m) and heading."""
        return cls(pos_ned_m=np.array(pos_ned_m, dtype=float), vel_ned_m_s=np.zeros(3), yaw_rad=yaw_rad)

    @classmethod
    def on_ground_idle(cls) -> "Setpoint":
        """Armed on the ground: motors spin at idle, controllers do nothing."""
        return cls(idle=True)
