"""One axis of a jerk-limited trajectory that follows a velocity setpoint (pure math, SI units).

The approach of PX4's VelocitySmoothing (src/lib/motion_planning/VelocitySmoothing.cpp): every
update replans, from the axis's current acceleration and velocity, the fastest profile that
reaches the velocity setpoint with |jerk| <= jerk_max and |acceleration| <= acc_max:

    jerk +J for t1 (acceleration ramps), 0 for t2 (constant acceleration), -J for t3 (ramps
    back to zero acceleration), then constant velocity;

J is +-jerk_max, its sign the direction the velocity must go once the current acceleration
has been ramped out. Several axes are made to arrive together (`synchronize`) by stretching the
faster ones to the slowest one's total time, so a 3-D velocity change keeps its direction.
"""
from __future__ import annotations

import math

_EPS = 1e-6


def _sign(x: float) -> int:
    return (x > 0.0) - (x < 0.0)


class JerkLimitedAxis:
    """Position (m), velocity (m/s) and acceleration (m/s^2) of one axis, with its limits."""

    __slots__ = ("jerk_max", "acc_max", "vel_max", "pos", "vel", "acc", "_vel_sp", "_dir", "_t1", "_t2", "_t3")

    def __init__(self, jerk_max: float, acc_max: float, vel_max: float) -> None:
        self.jerk_max = jerk_max      # m/s^3, > 0
        self.acc_max = acc_max        # m/s^2, > 0
        self.vel_max = vel_max        # m/s, > 0: the velocity setpoint is clamped to +-vel_max
        self.pos = self.vel = self.acc = 0.0
        self._vel_sp = 0.0
        self._dir = 0
        self._t1 = self._t2 = self._t3 = 0.0

    def reset(self, acc: float, vel: float, pos: float) -> None:
        self.acc, self.vel, self.pos = acc, vel, pos
        self._dir = 0
        self._t1 = self._t2 = self._t3 = 0.0

    @property
    def total_time_s(self) -> float:
        return self._t1 + self._t2 + self._t3

    def plan(self, vel_sp: float) -> None:
        """The fastest profile from the current state to vel_sp (clamped to +-vel_max)."""
        self._vel_sp = min(self.vel_max, max(-self.vel_max, vel_sp))
        self._dir = self._direction()
        if self._dir == 0:
            self._t1 = self._t2 = self._t3 = 0.0
            return
        j = self._dir * self.jerk_max
        a0, dv = self.acc, self._vel_sp - self.vel
        # t1 from dv = j t1^2 + 2 a0 t1 + a0^2 / (2 j), taking the root with t1, t3 >= 0
        root = math.sqrt(max(0.0, 2.0 * a0 * a0 + 4.0 * j * dv))
        t1 = 0.0
        for candidate in ((-a0 + 0.5 * root) / j, (-a0 - 0.5 * root) / j):
            if candidate >= 0.0 and a0 / j + candidate >= 0.0:
                t1 = candidate
                break
        t1 = max(0.0, self._saturate_t1(t1, j))
        t3 = max(0.0, a0 / j + t1)
        a1 = a0 + j * t1
        t2 = 0.0
        if abs(a1) > _EPS:
            t2 = (dv - a0 * t1 - 0.5 * j * t1 * t1 - a1 * t3 + 0.5 * j * t3 * t3) / a1
        self._t1, self._t2, self._t3 = t1, max(0.0, t2), t3

    def plan_in(self, total_s: float) -> None:
        """Replan the current setpoint to arrive in total_s (longer than the fastest profile)."""
        if self._dir == 0:
            return
        j = self._dir * self.jerk_max
        a0, dv = self.acc, self._vel_sp - self.vel
        # with t2 = T - t1 - t3, t3 = a0 / j + t1: -j t1^2 + (j T - a0) t1 + a0 T - a0^2 / (2 j) - dv = 0
        b = j * total_s - a0
        delta = (j * total_s) ** 2 + 2.0 * total_s * a0 * j - a0 * a0 - 4.0 * j * dv
        t1 = 0.0
        if delta >= 0.0:
            root = math.sqrt(delta)
            for candidate in ((-b + root) / (-2.0 * j), (-b - root) / (-2.0 * j)):
                candidate = max(0.0, candidate)
                t3 = a0 / j + candidate
                if t3 >= 0.0 and candidate + t3 <= total_s + _EPS:
                    t1 = candidate
                    break
        t1 = max(0.0, self._saturate_t1(t1, j))
        t3 = max(0.0, a0 / j + t1)
        self._t1, self._t2, self._t3 = t1, max(0.0, total_s - t1 - t3), t3

    def advance(self, dt_s: float) -> None:
        """Move along the planned profile by dt_s (>= 0)."""
        j = self._dir * self.jerk_max
        left = dt_s
        for jerk, duration in ((j, self._t1), (0.0, self._t2), (-j, self._t3)):
            step = min(left, duration)
            if step > 0.0:
                self._integrate(jerk, step)
                left -= step
        if left > 0.0:
            self.acc = 0.0
            self._integrate(0.0, left)

    def _integrate(self, jerk: float, t: float) -> None:
        a0, v0 = self.acc, self.vel
        self.pos += v0 * t + 0.5 * a0 * t * t + jerk * t * t * t / 6.0
        self.vel = v0 + a0 * t + 0.5 * jerk * t * t
        self.acc = a0 + jerk * t

    def _direction(self) -> int:
        """Which way the jerk must start: toward the setpoint from the velocity reached by
        ramping the current acceleration out; when that is the setpoint, against the acceleration."""
        a = self.acc
        vel_zero_acc = self.vel + a * abs(a) / (2.0 * self.jerk_max)
        direction = _sign(self._vel_sp - vel_zero_acc)
        return direction if direction != 0 else _sign(a)

    def _saturate_t1(self, t1: float, j: float) -> float:
        """Shorten t1 so the acceleration it reaches stays within +-acc_max."""
        a1 = self.acc + j * t1
        if a1 > self.acc_max:
            return (self.acc_max - self.acc) / j
        if a1 < -self.acc_max:
            return (-self.acc_max - self.acc) / j
        return t1


def synchronize(axes) -> None:
    """Stretch every planned axis to the longest total time among them (PX4
    VelocitySmoothing::timeSynchronization), so they reach their setpoints together."""
    longest = max(axis.total_time_s for axis in axes)
    if longest <= _EPS:
        return
    for axis in axes:
        if axis.total_time_s < longest:
            axis.plan_in(longest)
