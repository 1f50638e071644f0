"""The offboard setpoint stream: the last setpoint a companion sent, when it came and what it controls.

PX4's MAVLink receiver turns each SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT / SET_ATTITUDE_TARGET
into a setpoint and an offboard_control_mode (which of position, velocity, acceleration, attitude,
body rates it sets), stamped with the time it arrived; the commander counts the stream as present
while that stamp is newer than COM_OF_LOSS_T (PX4 HealthAndArmingChecks/checks/offboardCheck.cpp).
OffboardSetpoint is the setpoint (local NED of the estimator, SI; NaN: not set) with what it
controls, OffboardSignal the bookkeeping: the latest one and its simulation time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from autopilot.setpoint import inner_loop_problem, normalised

NAN3 = (math.nan, math.nan, math.nan)
NAN4 = (math.nan, math.nan, math.nan, math.nan)

# offboard_control_mode's flags, in the order PX4's commander picks the control mode from them
# (the first one set wins: PX4 commander ModeUtil/control_mode.cpp, NAVIGATION_STATE_OFFBOARD)
POSITION = "position"
VELOCITY = "velocity"
ACCELERATION = "acceleration"
ATTITUDE = "attitude"
BODY_RATE = "body_rate"


@dataclass(frozen=True)
class OffboardSetpoint:
    """A setpoint as PX4's receiver hands it on: NED m, m/s, m/s^2 in the estimator's local frame,
    yaw rad from north, yaw rate rad/s about NED z; q_ned_frd [w, x, y, z] unit, body rates FRD
    rad/s, collective thrust 0..1. NaN: not set."""
    pos_ned_m: tuple[float, float, float] = NAN3
    vel_ned_m_s: tuple[float, float, float] = NAN3
    acc_ned_m_s2: tuple[float, float, float] = NAN3
    yaw_rad: float = math.nan
    yawspeed_rad_s: float = math.nan
    q_ned_frd: tuple[float, float, float, float] = NAN4
    rate_frd_rad_s: tuple[float, float, float] = NAN3
    thrust: float = math.nan

    def __post_init__(self) -> None:
        """ValueError naming the field: wrong sizes, infinities, an attitude or body-rate setpoint
        Setpoint would refuse (setpoint.inner_loop_problem); q normalised (the MAVLink side refuses
        such messages before they get here: mavlink/offboard_messages.py)."""
        for name, size in (("pos_ned_m", 3), ("vel_ned_m_s", 3), ("acc_ned_m_s2", 3)):
            values = getattr(self, name)
            if len(values) != size or any(math.isinf(v) for v in values):
                raise ValueError(f"OffboardSetpoint.{name} must be {size} finite-or-NaN values, got {values}")
        for name in ("yaw_rad", "yawspeed_rad_s"):
            if math.isinf(getattr(self, name)):
                raise ValueError(f"OffboardSetpoint.{name} must be finite or NaN, got {getattr(self, name)}")
        problem = inner_loop_problem(self.q_ned_frd, self.rate_frd_rad_s, self.thrust)
        if problem is not None:
            raise ValueError(f"OffboardSetpoint.{problem}")
        object.__setattr__(self, "q_ned_frd", tuple(float(c) for c in normalised(self.q_ned_frd)))

    @cached_property
    def controls(self) -> tuple[str, ...]:
        """The offboard_control_mode flags it sets (PX4: a vector counts when not all NaN); computed
        once (the setpoint is frozen)."""
        return tuple(name for name, values in ((POSITION, self.pos_ned_m), (VELOCITY, self.vel_ned_m_s),
                                               (ACCELERATION, self.acc_ned_m_s2), (ATTITUDE, self.q_ned_frd),
                                               (BODY_RATE, self.rate_frd_rad_s))
                     if any(math.isfinite(v) for v in values))

    @cached_property
    def kind(self) -> str | None:
        """The control mode it selects: the first of position, velocity, acceleration, attitude,
        body rates it sets; None for none."""
        return self.controls[0] if self.controls else None


class OffboardSignal:
    """The latest offboard setpoint and its arrival time (simulation time, us)."""

    def __init__(self) -> None:
        self.latest: OffboardSetpoint | None = None
        self.received_us = -1

    def note(self, setpoint: OffboardSetpoint, t_us: int) -> None:
        """A setpoint arrived at t_us (one that sets something: the receiver rejects the rest)."""
        if setpoint.kind is None:
            raise ValueError("an offboard setpoint must set a position, velocity, acceleration, attitude or rates")
        self.latest = setpoint
        self.received_us = int(t_us)

    def recent(self, t_us: int, timeout_s: float) -> bool:
        """Newer than timeout_s at t_us (PX4: now < timestamp + COM_OF_LOSS_T)."""
        return self.received_us >= 0 and t_us < self.received_us + timeout_s * 1e6
