"""Smooth paths between waypoints: jerk- and acceleration-limited position, velocity and
acceleration setpoints (local NED: m, m/s, m/s^2), the approach of PX4's PositionSmoothing
(src/lib/motion_planning/PositionSmoothing.cpp) as FlightTaskAuto drives it.

Each update:
1. a velocity setpoint toward the target: its direction from the trajectory's position to a
   look-ahead point on the leg previous -> target (one second of flight ahead, at least the
   acceptance radius: PX4's L1 point), so a trajectory off the leg (cutting a corner) is led back
   onto it; its speed the cruise speed (the
   given one or MPC_XY_CRUISE, at most MPC_XY_VEL_MAX) limited to what can still brake to the
   speed at the target, which is zero at a stop and otherwise the speed of a turn on a circle
   tangent to both legs at the acceptance radius with MPC_XY_TRAJ_P x MPC_ACC_HOR of
   centripetal acceleration (path_speed.py); vertically MPC_Z_V_AUTO_UP / _DN likewise; while
   the trajectory turns toward a new leg its speed does not rise;
2. each axis follows that velocity with jerk <= MPC_JERK_AUTO and acceleration <= MPC_ACC_HOR
   (MPC_ACC_UP_MAX / MPC_ACC_DOWN_MAX vertically), the axes synchronised (jerk_limited.py);
3. the trajectory's time runs slower as the vehicle falls behind it (1 - error / MPC_XY_ERR_MAX
   horizontally, MPC_Z_ERR_MAX vertically), stopping at that error.

The mission walker decides when a waypoint is reached (within its acceptance radius, PX4's
navigator) and then passes the next triple; the smoother only shapes the flight between them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from autopilot.navigator.jerk_limited import JerkLimitedAxis, synchronize
from autopilot.navigator.path_speed import horizontal_speed_m_s, vertical_speed_m_s

# The look-ahead distance on the leg: max(acceptance radius, L1_TIME_S x the trajectory's
# horizontal speed, L1_MIN_M). Our choice: PX4 PositionSmoothing::_getL1Point uses
# max(acceptance radius, 5 m), which is the same at its default cruise speed (MPC_XY_CRUISE 5 m/s),
# but through a corner taken at the turn speed (1.7 m/s for 90 deg at a 2 m radius) a 5 m look-ahead
# leads the path back to the next leg only ~5 m past the corner, 0.6 m off it outside the
# acceptance circle; a look-ahead of one second of flight brings it back within the circle.
L1_TIME_S = 1.0
L1_MIN_M = 1.0
# Our choice: the look-ahead point is at least this many times the cross-track error ahead on the
# leg, so a path far off its leg (a reposition ordered across the current motion) meets it at no
# more than atan(1 / 1.5) = 34 deg instead of head-on, and does not swing through it.
INTERCEPT_AHEAD_PER_CROSS = 1.5
# PX4 PositionSmoothing::_isTurning: turning while the velocity is off the direction to the
# target by more than acos(0.98) (11.5 deg) at more than 0.2 m/s, outside the acceptance radius
TURNING_COS = 0.98
TURNING_MIN_SPEED_M_S = 0.2
# Our choice: a path has come to rest at a point (a task may hand over to a hold of the point
# itself) within this distance and below this speed; PX4 keeps smoothing toward a loiter point.
AT_REST_M = 0.3
AT_REST_SPEED_M_S = 0.3
# PX4 FlightTaskAuto::_updateTrajConstraints: the position control's vertical speed limits leave
# 20 % above MPC_Z_V_AUTO_UP / _DN for the altitude correction while a path is flown
CONTROL_VERTICAL_MARGIN = 1.2
# PX4 TrajectoryConstraints clampToXYNorm / clampToZNorm "accuracy": below this a limit scales
# only its own axes, so a rounding error does not stop the others
CLAMP_ACCURACY_M_S = 0.5


@dataclass(frozen=True)
class PathLimits:
    """The constraints of a path, PX4 parameter names in the comments."""
    cruise_m_s: float           # MPC_XY_CRUISE: horizontal speed when none is given
    vel_xy_max_m_s: float       # MPC_XY_VEL_MAX: no horizontal speed above it
    vel_up_m_s: float           # MPC_Z_V_AUTO_UP
    vel_down_m_s: float         # MPC_Z_V_AUTO_DN
    acc_xy_m_s2: float          # MPC_ACC_HOR
    acc_up_m_s2: float          # MPC_ACC_UP_MAX
    acc_down_m_s2: float        # MPC_ACC_DOWN_MAX
    jerk_m_s3: float            # MPC_JERK_AUTO
    turn_acc_gain: float        # MPC_XY_TRAJ_P: fraction of MPC_ACC_HOR used to turn at a waypoint
    alt_acceptance_m: float     # NAV_MC_ALT_RAD: vertical "turn" radius at a waypoint
    err_max_xy_m: float         # MPC_XY_ERR_MAX: horizontal lag that stops the trajectory (0: never)
    err_max_z_m: float          # MPC_Z_ERR_MAX: vertical lag that stops the trajectory (0: never)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            may_be_zero = f.name.startswith("err_max")
            if not (isinstance(value, (int, float)) and math.isfinite(value)
                    and (value >= 0.0 if may_be_zero else value > 0.0)):
                raise ValueError(f"PathLimits.{f.name} must be a finite number "
                                 f"{'>= 0' if may_be_zero else '> 0'}, got {value!r}")

    @property
    def control_climb_m_s(self) -> float:
        """The upward speed limit for the position control while the path is flown."""
        return CONTROL_VERTICAL_MARGIN * self.vel_up_m_s

    @property
    def control_descent_m_s(self) -> float:
        """The downward speed limit for the position control while the path is flown."""
        return CONTROL_VERTICAL_MARGIN * self.vel_down_m_s

    @classmethod
    def from_config(cls, cfg) -> "PathLimits":
        """From a CommanderConfig (autopilot/commander/params.py)."""
        return cls(cruise_m_s=cfg.mpc_xy_cruise, vel_xy_max_m_s=cfg.mpc_xy_vel_max,
                   vel_up_m_s=cfg.mpc_z_v_auto_up, vel_down_m_s=cfg.mpc_z_v_auto_dn,
                   acc_xy_m_s2=cfg.mpc_acc_hor, acc_up_m_s2=cfg.mpc_acc_up_max,
                   acc_down_m_s2=cfg.mpc_acc_down_max, jerk_m_s3=cfg.mpc_jerk_auto,
                   turn_acc_gain=cfg.mpc_xy_traj_p, alt_acceptance_m=cfg.nav_mc_alt_rad,
                   err_max_xy_m=cfg.mpc_xy_err_max, err_max_z_m=cfg.mpc_z_err_max)


class PathSetpoint:
    """What the smoother asks for now (one reused object: copy what you keep)."""
    __slots__ = ("pos_ned_m", "vel_ned_m_s", "acc_ned_m_s2")

    def __init__(self) -> None:
        self.pos_ned_m = [0.0, 0.0, 0.0]       # local NED, m
        self.vel_ned_m_s = [0.0, 0.0, 0.0]     # local NED, m/s
        self.acc_ned_m_s2 = [0.0, 0.0, 0.0]    # local NED, m/s^2

    def __repr__(self) -> str:
        return f"PathSetpoint(pos_ned_m={self.pos_ned_m}, vel_ned_m_s={self.vel_ned_m_s}, acc_ned_m_s2={self.acc_ned_m_s2})"


class PathSmoother:
    """A jerk-limited trajectory through waypoints; reset() where the vehicle is, then update()
    once per navigator step with the leg being flown."""

    def __init__(self, limits: PathLimits) -> None:
        self._axes = (JerkLimitedAxis(limits.jerk_m_s3, limits.acc_xy_m_s2, limits.vel_xy_max_m_s),
                      JerkLimitedAxis(limits.jerk_m_s3, limits.acc_xy_m_s2, limits.vel_xy_max_m_s),
                      JerkLimitedAxis(limits.jerk_m_s3, limits.acc_up_m_s2, limits.vel_up_m_s))
        self.limits = limits
        self._config = None
        self._speed_before_turn_m_s = 0.0
        self.setpoint = PathSetpoint()

    def apply_config(self, cfg) -> None:
        """Limits from a CommanderConfig, rebuilt when it is a new one (a parameter changed)."""
        if cfg is not self._config:
            self.limits = PathLimits.from_config(cfg)
            self._config = cfg

    @property
    def limits(self) -> PathLimits:
        return self._limits

    @limits.setter
    def limits(self, limits: PathLimits) -> None:
        if not isinstance(limits, PathLimits):
            raise ValueError(f"PathSmoother.limits must be a PathLimits, got {type(limits).__name__}")
        self._limits = limits
        for axis in self._axes:
            axis.jerk_max = limits.jerk_m_s3
        for axis in self._axes[:2]:
            axis.acc_max, axis.vel_max = limits.acc_xy_m_s2, limits.vel_xy_max_m_s

    def reset(self, pos_ned_m, vel_ned_m_s, acc_ned_m_s2=(0.0, 0.0, 0.0)) -> None:
        """Start the trajectory from this state (NED m, m/s, m/s^2)."""
        pos, vel, acc = (_vector3(name, v) for name, v in (("pos_ned_m", pos_ned_m), ("vel_ned_m_s", vel_ned_m_s),
                                                             ("acc_ned_m_s2", acc_ned_m_s2)))
        for i, axis in enumerate(self._axes):
            axis.reset(acc[i], vel[i], pos[i])
        self._speed_before_turn_m_s = 0.0
        self._write_setpoint()

    def update(self, dt_s: float, vehicle_pos_ned_m, previous_ned_m, target_ned_m, next_ned_m,
               speed_m_s: float, acceptance_radius_m: float) -> PathSetpoint:
        """Advance by dt_s on the leg previous -> target, then on to next (None: stop at the
        target) at speed_m_s horizontally (NaN or <= 0: MPC_XY_CRUISE). ValueError, state
        unchanged, on a bad argument."""
        dt_s, speed_m_s = _number("dt_s", dt_s), _number("speed_m_s", speed_m_s)
        radius_m = _number("acceptance_radius_m", acceptance_radius_m)
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError(f"PathSmoother.update: dt_s must be finite and >= 0, got {dt_s}")
        if not (math.isfinite(radius_m) and radius_m >= 0.0):
            raise ValueError(f"PathSmoother.update: acceptance_radius_m must be finite and >= 0, got {radius_m}")
        if math.isinf(speed_m_s):
            raise ValueError(f"PathSmoother.update: speed_m_s must be finite or NaN, got {speed_m_s}")
        vehicle = _vector3("vehicle_pos_ned_m", vehicle_pos_ned_m)
        previous = _vector3("previous_ned_m", previous_ned_m)
        target = _vector3("target_ned_m", target_ned_m)
        after = target if next_ned_m is None else _vector3("next_ned_m", next_ned_m)
        lim = self._limits
        cruise = speed_m_s if speed_m_s > 0.0 else lim.cruise_m_s      # NaN > 0 is False
        cruise = min(cruise, lim.vel_xy_max_m_s)
        self._set_vertical_limits(target[2] < self._axes[2].pos)
        vel_sp = self._velocity_setpoint(previous, target, after, cruise, radius_m)
        stretch_xy, stretch_z = self._time_stretch(vehicle)
        for axis, v in zip(self._axes, vel_sp):
            axis.plan(v)
        synchronize(self._axes)
        for axis, stretch in zip(self._axes, (stretch_xy, stretch_xy, stretch_z)):
            axis.advance(dt_s * stretch)
        self._write_setpoint()
        return self.setpoint

    def at_rest_at(self, point_ned_m, tolerance_m: float = AT_REST_M,
                   speed_tolerance_m_s: float = AT_REST_SPEED_M_S) -> bool:
        """The trajectory has (all but) stopped within tolerance_m of point (NED m)."""
        sp = self.setpoint
        distance = math.dist(sp.pos_ned_m, point_ned_m)
        return distance <= tolerance_m and math.hypot(*sp.vel_ned_m_s) <= speed_tolerance_m_s

    # ------------------------------------------------------------------ steps of an update
    def _set_vertical_limits(self, climbing: bool) -> None:
        lim, z = self._limits, self._axes[2]
        if climbing:
            z.acc_max, z.vel_max = lim.acc_up_m_s2, lim.vel_up_m_s
        else:
            z.acc_max, z.vel_max = lim.acc_down_m_s2, lim.vel_down_m_s

    def _velocity_setpoint(self, previous, target, after, cruise_m_s: float, radius_m: float):
        lim = self._limits
        traj = [axis.pos for axis in self._axes]
        l1_m = max(radius_m, L1_MIN_M, L1_TIME_S * math.hypot(self._axes[0].vel, self._axes[1].vel))
        aim = _look_ahead_point(traj, previous, target, radius_m, l1_m)
        xy_speed = horizontal_speed_m_s(traj, target, after, cruise_m_s, lim.jerk_m_s3, lim.acc_xy_m_s2,
                                        lim.turn_acc_gain * lim.acc_xy_m_s2, radius_m)
        if self._is_turning(traj, target, radius_m):
            xy_speed = min(self._speed_before_turn_m_s, xy_speed)
        else:
            self._speed_before_turn_m_s = xy_speed
        z = self._axes[2]
        z_speed = vertical_speed_m_s(traj, target, after, z.vel_max, lim.jerk_m_s3, z.acc_max, lim.alt_acceptance_m)
        d = [aim[i] - traj[i] for i in range(3)]
        norm = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if norm < 1e-9:
            return 0.0, 0.0, 0.0
        scale = math.hypot(xy_speed, z_speed) / norm
        v = [d[0] * scale, d[1] * scale, d[2] * scale]
        _clamp_xy(v, xy_speed)
        # the vertical part alone (PX4's clampToZNorm scales the whole vector): a trajectory off
        # the leg's altitude (a climb not yet settled when the leg starts) returns to it at the
        # vertical speed without holding the horizontal speed back
        v[2] = max(-z_speed, min(z_speed, v[2]))
        return v

    def _is_turning(self, traj, target, radius_m: float) -> bool:
        """The trajectory's velocity is off the direction to a target still outside the
        acceptance radius (PX4 PositionSmoothing::_isTurning)."""
        vn, ve = self._axes[0].vel, self._axes[1].vel
        dn, de = target[0] - traj[0], target[1] - traj[1]
        speed, dist = math.hypot(vn, ve), math.hypot(dn, de)
        if speed <= TURNING_MIN_SPEED_M_S or dist <= radius_m:
            return False
        return (vn * dn + ve * de) / (speed * dist) < TURNING_COS

    def _time_stretch(self, vehicle) -> tuple[float, float]:
        """How fast the trajectory's time runs (0..1) on the horizontal and vertical axes: slower
        as the vehicle falls behind a trajectory moving away from it."""
        lim = self._limits
        n, e, z = self._axes
        en, ee = n.pos - vehicle[0], e.pos - vehicle[1]
        stretch_xy = 1.0
        if lim.err_max_xy_m > 0.0 and en * n.vel + ee * e.vel >= 0.0:
            stretch_xy = 1.0 - min(1.0, math.hypot(en, ee) / lim.err_max_xy_m)
        ez = z.pos - vehicle[2]
        stretch_z = 1.0
        if lim.err_max_z_m > 0.0 and ez * z.vel >= 0.0:
            stretch_z = 1.0 - min(1.0, abs(ez) / lim.err_max_z_m)
        return stretch_xy, stretch_z

    def _write_setpoint(self) -> None:
        sp = self.setpoint
        for i, axis in enumerate(self._axes):
            sp.pos_ned_m[i], sp.vel_ned_m_s[i], sp.acc_ned_m_s2[i] = axis.pos, axis.vel, axis.acc


def _look_ahead_point(traj, previous, target, radius_m: float, l1_m: float):
    """Where to head: the point l1_m from the trajectory on the leg previous -> target (PX4
    PositionSmoothing::_getL1Point), at least INTERCEPT_AHEAD_PER_CROSS x the cross-track
    error ahead of the closest point; the target itself once within the acceptance radius of
    it, past it along the leg, or on a leg of no length."""
    leg = [target[i] - previous[i] for i in range(3)]
    leg_m = math.sqrt(leg[0] ** 2 + leg[1] ** 2 + leg[2] ** 2)
    if leg_m < 1e-6 or math.hypot(target[0] - traj[0], target[1] - traj[1]) <= radius_m:
        return target
    u = [c / leg_m for c in leg]
    along_m = sum((traj[i] - previous[i]) * u[i] for i in range(3))
    if along_m >= leg_m:
        return target
    closest = [previous[i] + u[i] * along_m for i in range(3)]
    cross_m = math.dist(closest, traj)
    ahead_m = math.sqrt(l1_m * l1_m - cross_m * cross_m) if l1_m > cross_m else 0.0
    ahead_m = max(ahead_m, INTERCEPT_AHEAD_PER_CROSS * cross_m)
    if along_m + ahead_m >= leg_m:
        return target
    return [closest[i] + u[i] * ahead_m for i in range(3)]


def _clamp_xy(v, max_xy: float) -> None:
    """Scale v so its horizontal norm is at most max_xy (PX4 clampToXYNorm)."""
    _clamp(v, (0, 1), math.hypot(v[0], v[1]), max_xy)


def _clamp(v, own_axes, norm: float, limit: float) -> None:
    """Scale all of v when norm exceeds limit; only own_axes when both are below
    CLAMP_ACCURACY_M_S, so a rounding error in one part does not stop the others."""
    if norm <= limit or norm < 1e-9:
        return
    k = limit / norm
    scaled = own_axes if (limit < CLAMP_ACCURACY_M_S and norm < CLAMP_ACCURACY_M_S) else (0, 1, 2)
    for i in scaled:
        v[i] *= k


def _number(name: str, value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"PathSmoother.update: {name} must be a number, got {value!r}") from None


def _vector3(name: str, value) -> list[float]:
    """value as 3 floats; ValueError naming the argument unless it is 3 finite numbers."""
    try:
        out = [float(x) for x in value]
    except (TypeError, ValueError):
        out = []
    if len(out) != 3 or not all(math.isfinite(x) for x in out):
        raise ValueError(f"PathSmoother: {name} must be 3 finite numbers (NED), got {value!r}")
    return out
