"""Orbit (PX4 POSCTL.ORBIT, MAV_CMD_DO_ORBIT): fly a circle around a centre at a tangential speed,
yawing as asked. Facts from PX4 src/modules/flight_mode_manager/tasks/Orbit/FlightTaskOrbit.cpp/.hpp.

- Approach: off the circle, fly straight to its closest point (at the centre's altitude) at
  MPC_XY_CRUISE, nose toward the centre; the circle is reached within ON_CIRCLE_RADIAL_M of the
  radius and NAV_MC_ALT_RAD of the altitude (PX4 _is_position_on_circle). A vehicle at the centre
  flies out along its heading.
- On the circle: horizontal velocity control with the tangential speed, a radial correction of
  (radius - distance) m/s per m, and the centripetal acceleration v^2 / r toward the centre as
  feed-forward (PX4 _generate_circle_setpoints); the altitude held at the centre's; facing the
  centre or the tangent, the yaw rate v / r as feed-forward (PX4 _yawspeed_setpoint).
- The shape: radius in [RADIUS_MIN_M, MC_ORBIT_RAD_MAX], speed within +-SPEED_MAX_M_S and lowered
  to sqrt(ACCEL_MAX_M_S2 r) (PX4 _sanitizeParams: "small radius + low velocity is better for
  safety"); positive speed is clockwise seen from above (PX4: the radius' sign is the direction).
- Yaw (ORBIT_YAW_BEHAVIOUR): front to the centre, the heading held when the orbit was
  commanded, uncontrolled, front along the tangent, or RC controlled (no RC here: uncontrolled);
  the yaw setpoint moves at most YAW_SLEW_RAD_S.
A new DO_ORBIT while orbiting changes only what it gives (`apply`) and approaches the circle again
when the vehicle is off it. Local NED, m, m/s, rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.commander.params import CommanderConfig
from autopilot.navigator.carrot import advance_3d
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.navigator.yaw_slew import YAW_SLEW_RAD_S, YawSlew
from autopilot.setpoint import Setpoint

ORBIT = "orbit"

RADIUS_MIN_M = 1.0              # PX4 FlightTaskOrbit.hpp _radius_min
SPEED_MAX_M_S = 10.0            # PX4 FlightTaskOrbit.hpp _velocity_max
ACCEL_MAX_M_S2 = 2.0            # PX4 FlightTaskOrbit.hpp _acceleration_max (centripetal)
ON_CIRCLE_RADIAL_M = 2.0        # PX4 FlightTaskOrbit.hpp _horizontal_acceptance_radius
DEFAULT_SPEED_M_S = 1.0         # PX4 FlightTaskOrbit::activate, _orbit_velocity = 1 (clockwise)
AT_CENTRE_M = 0.1               # our choice: closer than this to the centre, fly out along the heading

# ORBIT_YAW_BEHAVIOUR (MAVLink common.xml)
YAW_FRONT_TO_CENTRE = 0
YAW_HOLD_INITIAL_HEADING = 1
YAW_UNCONTROLLED = 2
YAW_FRONT_TANGENT = 3
YAW_RC_CONTROLLED = 4
YAW_UNCHANGED = 5
YAW_BEHAVIOUR_NAMES = {      # short, for STATUSTEXT (50 characters)
    YAW_FRONT_TO_CENTRE: "face centre", YAW_HOLD_INITIAL_HEADING: "hold heading",
    YAW_UNCONTROLLED: "free yaw", YAW_FRONT_TANGENT: "face tangent", YAW_RC_CONTROLLED: "RC yaw (free)",
}


@dataclass(frozen=True)
class OrbitShape:
    radius_m: float             # > 0
    speed_m_s: float            # tangential, + clockwise seen from above
    yaw_behaviour: int          # ORBIT_YAW_BEHAVIOUR 0..4

    @property
    def signed_radius_m(self) -> float:
        """ORBIT_EXECUTION_STATUS.radius: + clockwise (PX4 signNoZero(velocity) * radius)."""
        return self.radius_m if self.speed_m_s >= 0.0 else -self.radius_m


def sanitize(radius_m: float, speed_m_s: float, radius_max_m: float) -> tuple[float, float]:
    """PX4 FlightTaskOrbit::_sanitizeParams: radius clipped to [RADIUS_MIN_M, radius_max_m], speed
    to +-SPEED_MAX_M_S, then lowered to sqrt(ACCEL_MAX_M_S2 r) when v^2 >= ACCEL_MAX_M_S2 r."""
    radius = min(radius_max_m, max(RADIUS_MIN_M, radius_m))
    speed = min(SPEED_MAX_M_S, max(-SPEED_MAX_M_S, speed_m_s))
    if speed * speed >= ACCEL_MAX_M_S2 * radius:
        speed = math.copysign(math.sqrt(ACCEL_MAX_M_S2 * radius), speed)
    return radius, speed


def circle_yaw_rad(behaviour: int, c2p_n: float, c2p_e: float, clockwise: bool, initial_yaw_rad: float) -> float:
    """The yaw setpoint on the circle (PX4 _generate_circle_yaw_setpoints); NaN: uncontrolled.
    c2p: centre to vehicle, NED m."""
    if behaviour == YAW_HOLD_INITIAL_HEADING:
        return initial_yaw_rad
    if behaviour in (YAW_UNCONTROLLED, YAW_RC_CONTROLLED):
        return math.nan
    if behaviour == YAW_FRONT_TANGENT:
        s = 1.0 if clockwise else -1.0
        return math.atan2(s * c2p_n, -s * c2p_e)
    return math.atan2(-c2p_e, -c2p_n)              # front to the centre (PX4's default)


class OrbitTask:
    phase = ORBIT

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out
        self.shape = OrbitShape(RADIUS_MIN_M, DEFAULT_SPEED_M_S, YAW_FRONT_TO_CENTRE)
        self.centre_ned_m = [math.nan, math.nan, math.nan]
        self.approaching = True
        self._initial_yaw_rad = math.nan
        self._yaw = YawSlew(YAW_SLEW_RAD_S)     # PX4 slews the orbit's yaw setpoint at MPC_YAWRAUTO_MAX

    def apply(self, pos_ned_m, yaw_rad: float, centre_ned_m, shape: OrbitShape, new: bool,
              alt_rad_m: float) -> None:
        """Fly `shape` around centre_ned_m. A NaN centre axis keeps the orbit's (a new orbit: the
        vehicle's position, as PX4 FlightTaskOrbit::activate). The heading now is the one
        'hold initial heading' keeps (PX4 sets it at every command). Off the circle (radial
        ON_CIRCLE_RADIAL_M, vertical alt_rad_m), approach it again."""
        c = self.centre_ned_m
        for i in range(3):
            if math.isfinite(centre_ned_m[i]):
                c[i] = float(centre_ned_m[i])
            elif new or not math.isfinite(c[i]):
                c[i] = float(pos_ned_m[i])
        self.shape = shape
        self._initial_yaw_rad = yaw_rad
        if new:
            self._yaw.reset(math.nan)
        if new or not self.on_circle(pos_ned_m, alt_rad_m):
            self._start_approach(pos_ned_m, yaw_rad)

    def on_circle(self, pos_ned_m, alt_rad_m: float) -> bool:
        """Within ON_CIRCLE_RADIAL_M of the radius and alt_rad_m of the centre's altitude."""
        c = self.centre_ned_m
        dist = math.hypot(pos_ned_m[0] - c[0], pos_ned_m[1] - c[1])
        return abs(dist - self.shape.radius_m) < ON_CIRCLE_RADIAL_M and abs(pos_ned_m[2] - c[2]) < alt_rad_m

    def fly(self, dt_s: float, cfg: CommanderConfig, pos_ned_m, yaw_rad: float) -> Setpoint:
        if self.approaching and self.on_circle(pos_ned_m, cfg.nav_mc_alt_rad):
            self.approaching = False
        if self.approaching:
            return self._fly_approach(dt_s, cfg, pos_ned_m, yaw_rad)
        return self._fly_circle(dt_s, pos_ned_m, yaw_rad)

    # ------------------------------------------------------------------ approach
    def _start_approach(self, pos_ned_m, yaw_rad: float) -> None:
        self.approaching = True
        track, c, r = self._track, self.centre_ned_m, self.shape.radius_m
        dn, de = pos_ned_m[0] - c[0], pos_ned_m[1] - c[1]
        dist = math.hypot(dn, de)
        if dist < AT_CENTRE_M:
            heading = yaw_rad if math.isfinite(yaw_rad) else 0.0
            un, ue = math.cos(heading), math.sin(heading)
        else:
            un, ue = dn / dist, de / dist
        track.target = [c[0] + r * un, c[1] + r * ue, c[2]]
        track.carrot = [float(pos_ned_m[0]), float(pos_ned_m[1]), float(pos_ned_m[2])]

    def _fly_approach(self, dt_s: float, cfg: CommanderConfig, pos_ned_m, yaw_rad: float) -> Setpoint:
        track, c = self._track, self.centre_ned_m
        k = track.carrot
        vn, ve, vd = advance_3d(k, track.target, cfg.mpc_xy_cruise, cfg.mpc_z_v_auto_up, cfg.mpc_z_v_auto_dn, dt_s,
                                pos_ned_m, cfg.mpc_acc_hor, cfg.mpc_acc_down_max)
        to_centre_n, to_centre_e = c[0] - pos_ned_m[0], c[1] - pos_ned_m[1]
        face = math.atan2(to_centre_e, to_centre_n) if math.hypot(to_centre_n, to_centre_e) >= AT_CENTRE_M \
            else yaw_rad
        yaw = self._yaw.update(face, dt_s, yaw_rad)
        return self._out.fill(k[0], k[1], k[2], vn, ve, vd, yaw, max_climb=cfg.mpc_z_v_auto_up,
                              max_descent=cfg.mpc_z_v_auto_dn, max_xy=cfg.mpc_xy_cruise)

    # ------------------------------------------------------------------ on the circle
    def _fly_circle(self, dt_s: float, pos_ned_m, yaw_rad: float) -> Setpoint:
        c, shape = self.centre_ned_m, self.shape
        c2p_n, c2p_e = pos_ned_m[0] - c[0], pos_ned_m[1] - c[1]
        dist = math.hypot(c2p_n, c2p_e)
        un, ue = (c2p_n / dist, c2p_e / dist) if dist > 1e-6 else (1.0, 0.0)
        v, r = shape.speed_m_s, shape.radius_m
        radial_m_s = r - dist                              # PX4: (r - |c2p|) m/s toward the circle
        vn = -ue * v + radial_m_s * un
        ve = un * v + radial_m_s * ue
        a_in = v * v / r                                   # centripetal, toward the centre
        behaviour = shape.yaw_behaviour
        target = circle_yaw_rad(behaviour, c2p_n, c2p_e, v >= 0.0, self._initial_yaw_rad)
        yaw = self._yaw.update(target, dt_s, yaw_rad)
        # PX4: the yaw rate the circle needs as feed-forward, facing the centre or the tangent
        yawspeed = v / r if behaviour in (YAW_FRONT_TO_CENTRE, YAW_FRONT_TANGENT) else math.nan
        return self._out.fill(math.nan, math.nan, c[2], vn, ve, 0.0, yaw, acc_ned_m_s2=(-un * a_in, -ue * a_in, 0.0),
                              yawspeed_rad_s=yawspeed)
