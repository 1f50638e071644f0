"""Navigator: the setpoint each flight task flies, one update per iteration (pure logic, sim time).

Tasks, started by the commander on mode entry:
- idle      armed or not, on the ground: motors at idle (Setpoint.idle).
- hold      hold the stopping point reached when the task started (AUTO.LOITER, RC-less POSCTL).
- takeoff   hold xy, climb at MPC_TKO_SPEED to the takeoff altitude above home; `takeoff_done`
            once within NAV_MC_ALT_RAD of it.
- land      hold xy, descend at MPC_Z_V_AUTO_DN above MPC_LAND_ALT1, blending to MPC_LAND_SPEED
            at MPC_LAND_ALT2 and below (heights above home); idle once the land detector
            reports ground contact (PX4 v1.10 cuts thrust there to see whether the vehicle is
            landed).
- rtl       climb to the return altitude, fly home at MPC_XY_CRUISE, descend to
            RTL_DESCEND_ALT, wait RTL_LAND_DELAY, land at home.
- reposition  fly to a point at a given horizontal speed (climbing or descending to its
            altitude at MPC_Z_V_AUTO_UP / MPC_Z_V_AUTO_DN), then hold it (PX4 MAV_CMD_DO_REPOSITION
            in Hold mode).

Moving targets ("carrots") carry a velocity feed-forward, slow down to stop at their target
braking at BRAKE_DECEL_M_S2, and never run more than CARROT_LEAD_M ahead of the vehicle, so a
slow vehicle is led, not dragged. All positions are local NED (m)
from the estimator's origin; heights "above home" are -(pos_d - home_d).
"""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig
from autopilot.setpoint import Setpoint

# Our choices (not PX4 values):
CARROT_LEAD_M = 2.0            # how far a moving target may run ahead of the vehicle, m
YAW_TOWARD_HOME_MIN_DIST_M = 5.0  # Return turns the nose toward home only beyond this distance, m
# Braking deceleration for the stopping point a hold captures (PX4 MPC_ACC_HOR default 3 m/s^2;
# PX4 Navigator::calculate_breaking_stop holds where a braking vehicle comes to rest).
BRAKE_DECEL_M_S2 = 3.0
MAX_DT_S = 0.1                 # a carrot never moves by more than this much time per update, s

IDLE = "idle"
HOLD = "hold"
TAKEOFF = "takeoff"
LAND = "land"
RTL_CLIMB = "rtl_climb"
RTL_RETURN = "rtl_return"
RTL_DESCEND = "rtl_descend"
RTL_LOITER = "rtl_loiter"
RTL_LAND = "rtl_land"
REPOSITION = "reposition"

_LANDING_PHASES = (LAND, RTL_LAND)
_RTL_PHASES = (RTL_CLIMB, RTL_RETURN, RTL_DESCEND, RTL_LOITER, RTL_LAND)


def stopping_point(pos_ned_m, vel_ned_m_s) -> tuple[float, float, float]:
    """Where a vehicle at pos with velocity vel comes to rest braking at BRAKE_DECEL_M_S2."""
    out = []
    for p, v in zip(pos_ned_m, vel_ned_m_s):
        v = v if math.isfinite(v) else 0.0
        out.append(p + v * abs(v) / (2.0 * BRAKE_DECEL_M_S2))
    return out[0], out[1], out[2]


def land_descent_speed_m_s(height_above_home_m: float, cfg: CommanderConfig) -> float:
    """Descent speed for a landing at a height above home (PX4 MPC_LAND_ALT1/ALT2 profile)."""
    fast, slow = cfg.mpc_z_v_auto_dn, cfg.mpc_land_speed
    if not math.isfinite(height_above_home_m):
        return slow
    alt1, alt2 = cfg.mpc_land_alt1, cfg.mpc_land_alt2
    if height_above_home_m <= alt2 or alt1 <= alt2:
        return slow if height_above_home_m <= alt2 else fast
    if height_above_home_m >= alt1:
        return fast
    frac = (height_above_home_m - alt2) / (alt1 - alt2)
    return slow + frac * (fast - slow)


class Navigator:
    """Holds the current task and fills one reused Setpoint per update."""

    def __init__(self, config: CommanderConfig | None = None) -> None:
        self._cfg = config if config is not None else CommanderConfig.defaults()
        self.setpoint = Setpoint.on_ground_idle()
        self.phase = IDLE
        self.takeoff_done = False
        self._t_us = -1
        self._target = [math.nan, math.nan, math.nan]   # hold / final target, NED m
        self._carrot = [math.nan, math.nan, math.nan]   # moving target, NED m
        self._yaw_rad = math.nan
        self._takeoff_alt_m = math.nan                  # above home
        self._started = False
        self._rtl_return_alt_m = math.nan               # above home
        self._loiter_until_us = -1
        self._vz_sp_down_m_s = math.nan
        self._reposition_speed_m_s = math.nan

    # ------------------------------------------------------------------ configuration and state
    def apply_config(self, config: CommanderConfig) -> None:
        self._cfg = config

    @property
    def is_landing(self) -> bool:
        return self.phase in _LANDING_PHASES

    @property
    def is_rtl(self) -> bool:
        return self.phase in _RTL_PHASES

    @property
    def target_ned_m(self) -> tuple[float, float, float]:
        """The task's fixed target (hold point, takeoff point, Return altitude point), NED m."""
        t = self._target
        return (t[0], t[1], t[2])

    @property
    def vz_setpoint_down_m_s(self) -> float:
        """Commanded vertical speed (down positive) of the last update; NaN when idle."""
        return self._vz_sp_down_m_s

    # ------------------------------------------------------------------ task starts
    def start_idle(self) -> None:
        self.phase = IDLE

    def start_hold(self, pos_ned_m, vel_ned_m_s, yaw_rad: float) -> None:
        """Hold where the vehicle comes to rest from its current motion."""
        self.phase = HOLD
        self._target = list(stopping_point(pos_ned_m, vel_ned_m_s))
        self._yaw_rad = yaw_rad

    def hold_at(self, target_ned_m, yaw_rad: float) -> None:
        """Hold a given point (after a takeoff, PX4 holds the takeoff point)."""
        self.phase = HOLD
        self._target = [float(x) for x in target_ned_m]
        self._yaw_rad = yaw_rad

    def start_takeoff(self, alt_above_home_m: float) -> None:
        """Climb to alt_above_home_m; the climb starts from where the vehicle is at first armed update."""
        self.phase = TAKEOFF
        self.takeoff_done = False
        self._takeoff_alt_m = float(alt_above_home_m)
        self._started = False

    def start_land(self, pos_ned_m, vel_ned_m_s, yaw_rad: float) -> None:
        self.phase = LAND
        sp = stopping_point(pos_ned_m, vel_ned_m_s)
        self._target = [sp[0], sp[1], math.nan]
        self._yaw_rad = yaw_rad

    def start_rtl(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, home_ned_m) -> None:
        cfg = self._cfg
        sp = stopping_point(pos_ned_m, vel_ned_m_s)
        alt_m = home_ned_m[2] - pos_ned_m[2]
        dist_m = math.hypot(home_ned_m[0] - pos_ned_m[0], home_ned_m[1] - pos_ned_m[1])
        # Within RTL_MIN_DIST of home the vehicle returns at its current altitude.
        self._rtl_return_alt_m = alt_m if dist_m < cfg.rtl_min_dist else max(alt_m, cfg.rtl_return_alt)
        self._yaw_rad = yaw_rad
        self._carrot = [sp[0], sp[1], pos_ned_m[2]]
        self._target = [sp[0], sp[1], home_ned_m[2] - self._rtl_return_alt_m]
        if alt_m < self._rtl_return_alt_m - cfg.nav_mc_alt_rad:
            self.phase = RTL_CLIMB
        else:
            self._start_rtl_return(pos_ned_m, home_ned_m)

    def start_reposition(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, target_ned_m, speed_m_s: float) -> None:
        """Fly to target_ned_m (down NaN: keep the altitude, that of the point held when holding)
        at speed_m_s horizontally, then hold it. yaw_rad NaN: face the target when it is farther
        than YAW_TOWARD_HOME_MIN_DIST_M, else keep the heading."""
        sp = stopping_point(pos_ned_m, vel_ned_m_s)
        if math.isfinite(target_ned_m[2]):
            target_d = float(target_ned_m[2])
        elif self.phase in (HOLD, REPOSITION) and math.isfinite(self._target[2]):
            target_d = self._target[2]
        else:
            target_d = float(pos_ned_m[2])
        self.phase = REPOSITION
        self._carrot = [sp[0], sp[1], float(pos_ned_m[2])]
        self._target = [float(target_ned_m[0]), float(target_ned_m[1]), target_d]
        self._reposition_speed_m_s = float(speed_m_s)
        if math.isfinite(yaw_rad):
            self._yaw_rad = float(yaw_rad)
        else:
            dn, de = self._target[0] - pos_ned_m[0], self._target[1] - pos_ned_m[1]
            self._yaw_rad = math.atan2(de, dn) if math.hypot(dn, de) > YAW_TOWARD_HOME_MIN_DIST_M else yaw_rad

    # ------------------------------------------------------------------ update
    def update(self, t_us: int, armed: bool, pos_ned_m, vel_ned_m_s, yaw_rad: float,
               home_ned_m, landed: bool, ground_contact: bool, maybe_landed: bool) -> Setpoint:
        """The setpoint for this iteration. home_ned_m may hold NaN when no home is set."""
        dt_s = 0.0 if self._t_us < 0 else min(MAX_DT_S, max(0.0, (t_us - self._t_us) * 1e-6))
        self._t_us = t_us
        phase = self.phase
        if not armed or phase == IDLE:
            return self._idle()
        if not (math.isfinite(pos_ned_m[0]) and math.isfinite(pos_ned_m[2])):
            return self._no_position(landed)
        if phase == HOLD:
            return self._hold(pos_ned_m, vel_ned_m_s, yaw_rad, landed)
        if phase == TAKEOFF:
            return self._takeoff(dt_s, pos_ned_m, yaw_rad, home_ned_m)
        if phase == LAND or phase == RTL_LAND:
            return self._land(pos_ned_m, home_ned_m, ground_contact, maybe_landed)
        if phase == REPOSITION:
            return self._reposition(dt_s, pos_ned_m, yaw_rad)
        return self._rtl(t_us, dt_s, pos_ned_m, home_ned_m, landed)

    # ------------------------------------------------------------------ tasks
    def _idle(self) -> Setpoint:
        sp = self.setpoint
        sp.idle = True
        sp.pos_ned_m[:] = math.nan
        sp.vel_ned_m_s[:] = math.nan
        sp.yaw_rad = math.nan
        sp.max_climb_m_s = sp.max_descent_m_s = sp.max_speed_xy_m_s = math.nan
        self._vz_sp_down_m_s = math.nan
        return sp

    def _no_position(self, landed: bool) -> Setpoint:
        """No position estimate: idle on the ground, else stop moving (velocity zero)."""
        if landed:
            return self._idle()
        return self._fill(math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, self._yaw_rad)

    def _hold(self, pos_ned_m, vel_ned_m_s, yaw_rad: float, landed: bool) -> Setpoint:
        if landed:
            return self._idle()
        t = self._target
        if not (math.isfinite(t[0]) and math.isfinite(t[2])):
            # Hold started without a position (e.g. at boot): hold where the vehicle stops now.
            self._target = t = list(stopping_point(pos_ned_m, vel_ned_m_s))
            self._yaw_rad = yaw_rad if math.isnan(self._yaw_rad) else self._yaw_rad
        return self._fill(t[0], t[1], t[2], 0.0, 0.0, 0.0, self._yaw_rad)

    def _takeoff(self, dt_s: float, pos_ned_m, yaw_rad: float, home_ned_m) -> Setpoint:
        cfg = self._cfg
        if not self._started:
            self._started = True
            self._target = [pos_ned_m[0], pos_ned_m[1], home_ned_m[2] - self._takeoff_alt_m]
            self._carrot = [pos_ned_m[0], pos_ned_m[1], pos_ned_m[2]]
            self._yaw_rad = yaw_rad
        target_d = self._target[2]
        speed = approach_speed_m_s(cfg.mpc_tko_speed, self._carrot[2] - target_d)
        carrot_d = _advance_1d(self._carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
        self._carrot[2] = carrot_d
        ff_d = -speed if carrot_d > target_d else 0.0
        speed = cfg.mpc_tko_speed
        if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad:
            self.takeoff_done = True
        return self._fill(self._target[0], self._target[1], carrot_d, 0.0, 0.0, ff_d, self._yaw_rad,
                          max_climb=speed)

    def _reposition(self, dt_s: float, pos_ned_m, yaw_rad: float) -> Setpoint:
        cfg = self._cfg
        t, c = self._target, self._carrot
        remaining_m = math.hypot(t[0] - c[0], t[1] - c[1])
        speed = approach_speed_m_s(self._reposition_speed_m_s, remaining_m)
        cn, ce, vn, ve = _advance_2d(c[0], c[1], t[0], t[1], speed, dt_s, pos_ned_m[0], pos_ned_m[1], CARROT_LEAD_M)
        climbing = t[2] < c[2]
        vz_max = cfg.mpc_z_v_auto_up if climbing else cfg.mpc_z_v_auto_dn
        vz = approach_speed_m_s(vz_max, abs(t[2] - c[2]))
        cd = _advance_1d(c[2], t[2], vz * dt_s, pos_ned_m[2], CARROT_LEAD_M)
        c[0], c[1], c[2] = cn, ce, cd
        if cn == t[0] and ce == t[1] and cd == t[2]:
            self.hold_at(t, self._yaw_rad if math.isfinite(self._yaw_rad) else yaw_rad)
            return self._fill(t[0], t[1], t[2], 0.0, 0.0, 0.0, self._yaw_rad)
        vd = 0.0 if cd == t[2] else (-vz if climbing else vz)
        return self._fill(cn, ce, cd, vn, ve, vd, self._yaw_rad, max_climb=cfg.mpc_z_v_auto_up,
                          max_descent=cfg.mpc_z_v_auto_dn, max_xy=self._reposition_speed_m_s)

    def _land(self, pos_ned_m, home_ned_m, ground_contact: bool, maybe_landed: bool) -> Setpoint:
        if ground_contact or maybe_landed:
            # PX4 v1.10 limit_thrust_during_landing: thrust off at ground contact, "this will help
            # to decide if we are actually landed or not"; a false contact in the air drops
            # ground contact at once (vertical movement) and the descent resumes.
            return self._idle()
        height_m = home_ned_m[2] - pos_ned_m[2]
        vz = land_descent_speed_m_s(height_m, self._cfg)
        t = self._target
        return self._fill(t[0], t[1], math.nan, 0.0, 0.0, vz, self._yaw_rad, max_descent=vz)

    def _rtl(self, t_us: int, dt_s: float, pos_ned_m, home_ned_m, landed: bool) -> Setpoint:
        cfg = self._cfg
        phase = self.phase
        if phase == RTL_CLIMB:
            target_d = self._target[2]
            speed = approach_speed_m_s(cfg.mpc_z_v_auto_up, self._carrot[2] - target_d)
            carrot_d = _advance_1d(self._carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
            self._carrot[2] = carrot_d
            if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad:
                self._start_rtl_return(pos_ned_m, home_ned_m)
                return self._rtl(t_us, 0.0, pos_ned_m, home_ned_m, landed)
            ff_d = -speed if carrot_d > target_d else 0.0
            return self._fill(self._target[0], self._target[1], carrot_d, 0.0, 0.0, ff_d, self._yaw_rad,
                              max_climb=cfg.mpc_z_v_auto_up)
        if phase == RTL_RETURN:
            remaining_m = math.hypot(home_ned_m[0] - self._carrot[0], home_ned_m[1] - self._carrot[1])
            speed = approach_speed_m_s(cfg.mpc_xy_cruise, remaining_m)
            cn, ce, vn, ve = _advance_2d(self._carrot[0], self._carrot[1], home_ned_m[0], home_ned_m[1],
                                          speed, dt_s, pos_ned_m[0], pos_ned_m[1], CARROT_LEAD_M)
            self._carrot[0], self._carrot[1] = cn, ce
            dist_m = math.hypot(home_ned_m[0] - pos_ned_m[0], home_ned_m[1] - pos_ned_m[1])
            carrot_home = cn == home_ned_m[0] and ce == home_ned_m[1]
            if carrot_home and dist_m < cfg.nav_acc_rad:
                self._start_rtl_descend(pos_ned_m, home_ned_m)
                return self._rtl(t_us, 0.0, pos_ned_m, home_ned_m, landed)
            return self._fill(cn, ce, self._target[2], vn, ve, 0.0, self._yaw_rad, max_xy=cfg.mpc_xy_cruise)
        if phase == RTL_DESCEND:
            target_d = self._target[2]
            speed = approach_speed_m_s(cfg.mpc_z_v_auto_dn, target_d - self._carrot[2])
            carrot_d = _advance_1d(self._carrot[2], target_d, speed * dt_s, pos_ned_m[2], CARROT_LEAD_M)
            self._carrot[2] = carrot_d
            if abs(pos_ned_m[2] - target_d) < cfg.nav_mc_alt_rad:
                self._start_rtl_loiter(t_us)
                return self._rtl(t_us, 0.0, pos_ned_m, home_ned_m, landed)
            ff_d = speed if carrot_d < target_d else 0.0
            return self._fill(home_ned_m[0], home_ned_m[1], carrot_d, 0.0, 0.0, ff_d, self._yaw_rad,
                              max_descent=cfg.mpc_z_v_auto_dn)
        # RTL_LOITER
        if self._loiter_until_us >= 0 and t_us >= self._loiter_until_us:
            self.phase = RTL_LAND
            self._target = [home_ned_m[0], home_ned_m[1], math.nan]
            return self._land(pos_ned_m, home_ned_m, False, False)
        return self._fill(home_ned_m[0], home_ned_m[1], self._target[2], 0.0, 0.0, 0.0, self._yaw_rad)

    def _start_rtl_return(self, pos_ned_m, home_ned_m) -> None:
        self.phase = RTL_RETURN
        self._carrot[0], self._carrot[1] = self._target[0], self._target[1]
        dn, de = home_ned_m[0] - pos_ned_m[0], home_ned_m[1] - pos_ned_m[1]
        if math.hypot(dn, de) > YAW_TOWARD_HOME_MIN_DIST_M:
            self._yaw_rad = math.atan2(de, dn)

    def _start_rtl_descend(self, pos_ned_m, home_ned_m) -> None:
        descend_d = home_ned_m[2] - self._cfg.rtl_descend_alt
        self._carrot[2] = self._target[2]
        if self._target[2] < descend_d - self._cfg.nav_mc_alt_rad:
            self.phase = RTL_DESCEND
            self._target[2] = descend_d
        else:
            self._start_rtl_loiter(self._t_us)

    def _start_rtl_loiter(self, t_us: int) -> None:
        self.phase = RTL_LOITER
        delay_s = self._cfg.rtl_land_delay
        self._loiter_until_us = -1 if delay_s < 0 else t_us + int(round(delay_s * 1e6))

    # ------------------------------------------------------------------ setpoint filling
    def _fill(self, pn, pe, pd, vn, ve, vd, yaw_rad, max_climb=math.nan, max_descent=math.nan,
              max_xy=math.nan) -> Setpoint:
        sp = self.setpoint
        sp.idle = False
        p, v = sp.pos_ned_m, sp.vel_ned_m_s
        p[0], p[1], p[2] = pn, pe, pd
        v[0], v[1], v[2] = vn, ve, vd
        sp.yaw_rad = yaw_rad
        sp.max_climb_m_s, sp.max_descent_m_s, sp.max_speed_xy_m_s = max_climb, max_descent, max_xy
        # For the land detector: the commanded vertical speed (a velocity setpoint or the
        # feed-forward of a moving target; 0 when an altitude is held).
        self._vz_sp_down_m_s = vd
        return sp


def approach_speed_m_s(speed_m_s: float, remaining_m: float) -> float:
    """Cruise speed capped so a target moving at it can stop at BRAKE_DECEL_M_S2 in remaining_m."""
    return min(speed_m_s, math.sqrt(2.0 * BRAKE_DECEL_M_S2 * max(0.0, remaining_m)))


def _advance_1d(carrot: float, target: float, step: float, vehicle: float, lead: float) -> float:
    """Move carrot toward target by step, never more than lead ahead of the vehicle."""
    if carrot < target:
        nxt = min(target, carrot + step, vehicle + lead)
        return max(carrot, nxt) if nxt >= carrot else carrot
    if carrot > target:
        nxt = max(target, carrot - step, vehicle - lead)
        return min(carrot, nxt) if nxt <= carrot else carrot
    return carrot


def _advance_2d(cn, ce, tn, te, speed, dt_s, vn_pos, ve_pos, lead):
    """Move a 2-D carrot toward (tn, te) at speed, at most lead ahead of the vehicle.

    Returns the new carrot and the feed-forward velocity (zero once the carrot is at the target).
    """
    dn, de = tn - cn, te - ce
    dist = math.hypot(dn, de)
    if dist <= 1e-9:
        return tn, te, 0.0, 0.0
    un, ue = dn / dist, de / dist
    step = speed * dt_s
    # Lead limit: the carrot stays within `lead` of the vehicle's projection on the path.
    ahead = (cn - vn_pos) * un + (ce - ve_pos) * ue
    step = max(0.0, min(step, lead - ahead))
    if step >= dist:
        return tn, te, 0.0, 0.0
    return cn + un * step, ce + ue * step, un * speed, ue * speed
