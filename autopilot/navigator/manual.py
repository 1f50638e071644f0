"""The manual modes flown from the sticks, on the cascade's existing paths (docs/flight_stack.md):

- POSITION (POSCTL, PX4 FlightTaskManualPosition, MPC_POS_MODE 0 "direct velocity"): the roll and
  pitch sticks (deadzone MPC_HOLD_DZ, expo MPC_XY_MAN_EXPO, length at most 1) command a horizontal
  velocity up to MPC_VEL_MANUAL in the heading frame; centred sticks brake, and below MPC_HOLD_MAX_XY
  the position is locked (held). Throttle: climb rate (below).
- ALTITUDE (ALTCTL, PX4 FlightTaskManualAltitude + StickTiltXY): the roll and pitch sticks command
  a horizontal acceleration, |stick| tan(MPC_MAN_TILT_MAX) g in the heading frame, flown without
  velocity feedback (the cascade's acceleration-only axes), so centred sticks level the vehicle
  and it drifts. Throttle: climb rate.
- Climb rate (both): the throttle (deadzone, expo MPC_Z_MAN_EXPO) commands up to MPC_Z_VEL_MAX_UP /
  _DN; centred, below MPC_HOLD_MAX_Z, the altitude is locked. Yaw: the yaw stick (expo MPC_YAW_EXPO)
  commands a yaw rate up to MPC_MAN_Y_MAX (a yaw-rate setpoint, the heading free); centred, the
  heading is locked (PX4 StickYaw). On the ground the motors idle until the throttle is above 65 %
  of the stick (PX4 _checkTakeoff: zero-centred throttle > 0.3).
- STABILIZED (STABILIZED and MANUAL, PX4 mc_att_control generate_attitude_setpoint): tilt toward
  the roll/pitch stick, |stick| MPC_MAN_TILT_MAX at most; the yaw setpoint integrates the yaw
  stick's MPC_MAN_Y_MAX rate (not while the throttle is at its bottom 5 %, nor on the ground, where it
  follows the heading) with that rate as feed-forward; thrust from the throttle curve (MPC_THR_CURVE:
  MPC_MANTHR_MIN at the bottom, 0 once landed, MPC_THR_HOVER at mid stick, MPC_THR_MAX at the top).
- ACRO (PX4 MulticopterRateControl): body rates superexpo(stick, MC_ACRO_EXPO(_Y),
  MC_ACRO_SUPEXPO(Y)) times MC_ACRO_R/P/Y_MAX, thrust (throttle + 1) / 2.
- STABILIZED and ACRO on the ground: idle while the thrust asked is at most the idle thrust.

The sticks come from a source (commander/manual_mode.ManualMode: .sticks(t_us), .config), centred
while the signal is not present (PX4 Sticks zeroes them on a timeout).
"""
from __future__ import annotations

import math

from autopilot.navigator import stick_shaping as shape
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.navigator.yaw_slew import wrap_pi
from autopilot.setpoint import Setpoint
from contract.physical_constants import STANDARD_GRAVITY_M_S2

POSITION = "position"
ALTITUDE = "altitude"
STABILIZED = "stabilized"
ACRO = "acro"
PHASES = {POSITION: "manual_position", ALTITUDE: "manual_altitude", STABILIZED: "manual_stabilized",
          ACRO: "manual_acro"}
TAKEOFF_THROTTLE = 0.3        # PX4 FlightTaskManualAltitude::_checkTakeoff (throttle in [-1, 1])
YAW_FROZEN_THROTTLE = -0.9    # PX4 mc_att_control: the yaw setpoint does not move below this throttle
NAN3 = (math.nan, math.nan, math.nan)
NAN4 = (math.nan, math.nan, math.nan, math.nan)


class ManualTask:
    phase = PHASES[POSITION]

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out
        self.kind = POSITION
        self._source = None
        self._lock_ne = (math.nan, math.nan)
        self._lock_d = math.nan
        self._yaw_lock = math.nan
        self._man_yaw = math.nan

    def start(self, kind: str, source, yaw_rad: float) -> None:
        """Fly `kind` from source's sticks; the heading held is yaw_rad until the yaw stick moves."""
        if kind not in PHASES:
            raise ValueError(f"manual task kind must be one of {sorted(PHASES)}, got {kind!r}")
        self.kind, self.phase, self._source = kind, PHASES[kind], source
        self._lock_ne, self._lock_d = (math.nan, math.nan), math.nan
        self._yaw_lock = self._man_yaw = float(yaw_rad)
        self._track.yaw_rad = float(yaw_rad)

    def fly(self, t_us: int, dt_s: float, pos_ned_m, vel_ned_m_s, yaw_rad: float, landed: bool) -> Setpoint:
        sticks = self._source.sticks(t_us)
        cfg = self._source.config
        if self.kind in (POSITION, ALTITUDE):
            return self._fly_climb_rate_mode(sticks, cfg, pos_ned_m, vel_ned_m_s, yaw_rad, landed)
        if self.kind == STABILIZED:
            return self._fly_stabilized(sticks, cfg, dt_s, yaw_rad, landed)
        return self._fly_acro(sticks, cfg, landed)

    # ------------------------------------------------------------------ POSCTL and ALTCTL
    def _fly_climb_rate_mode(self, s, cfg, pos, vel, yaw_rad: float, landed: bool) -> Setpoint:
        if landed and not s.throttle > TAKEOFF_THROTTLE:
            self._lock_ne, self._lock_d, self._yaw_lock = (math.nan, math.nan), math.nan, yaw_rad
            return self._out.idle()
        dz = cfg.mpc_hold_dz
        climb = shape.expo_deadzone(s.throttle, cfg.mpc_z_man_expo, dz)         # + up
        vd_m_s = -climb * (cfg.mpc_z_vel_max_up if climb > 0.0 else cfg.mpc_z_vel_max_dn)
        if climb != 0.0:
            self._lock_d = math.nan
        elif math.isnan(self._lock_d) and math.isfinite(pos[2]) and _stopped(vel[2], cfg.mpc_hold_max_z):
            self._lock_d = float(pos[2])
        yawspeed = shape.expo_deadzone(s.yaw, cfg.mpc_yaw_expo, dz) * math.radians(cfg.mpc_man_y_max)
        if yawspeed != 0.0:
            self._yaw_lock = math.nan
        elif math.isnan(self._yaw_lock):
            self._yaw_lock = yaw_rad
        heading = yaw_rad if math.isnan(self._yaw_lock) else self._yaw_lock
        self._track.yaw_rad = heading
        yaw_ff = yawspeed if yawspeed != 0.0 else math.nan
        pd = self._lock_d
        vd = 0.0 if math.isfinite(pd) else vd_m_s
        if self.kind == ALTITUDE:
            fwd, right = shape.limit_unit_length(s.pitch, s.roll)
            scale = math.tan(math.radians(cfg.mpc_man_tilt_max)) * STANDARD_GRAVITY_M_S2
            an, ae = shape.rotate_by_yaw(fwd * scale, right * scale, heading)
            return self._out.fill(math.nan, math.nan, pd, math.nan, math.nan, vd, self._yaw_lock,
                                  acc_ned_m_s2=(an, ae, math.nan), yawspeed_rad_s=yaw_ff)
        fwd, right = shape.limit_unit_length(shape.expo_deadzone(s.pitch, cfg.mpc_xy_man_expo, dz),
                                             shape.expo_deadzone(s.roll, cfg.mpc_xy_man_expo, dz))
        vn, ve = shape.rotate_by_yaw(fwd * cfg.mpc_vel_manual, right * cfg.mpc_vel_manual, heading)
        if fwd != 0.0 or right != 0.0:
            self._lock_ne = (math.nan, math.nan)
        elif (math.isnan(self._lock_ne[0]) and math.isfinite(pos[0]) and math.isfinite(pos[1])
              and _stopped(math.hypot(vel[0], vel[1]), cfg.mpc_hold_max_xy)):
            self._lock_ne = (float(pos[0]), float(pos[1]))
        pn, pe = self._lock_ne
        return self._out.fill(pn, pe, pd, vn, ve, vd, self._yaw_lock, yawspeed_rad_s=yaw_ff)

    # ------------------------------------------------------------------ STABILIZED, MANUAL and ACRO
    def _fly_stabilized(self, s, cfg, dt_s: float, yaw_rad: float, landed: bool) -> Setpoint:
        thrust = shape.throttle_curve(s.throttle, 0.0 if landed else cfg.mpc_manthr_min, cfg.mpc_thr_hover,
                                      cfg.mpc_thr_max, cfg.mpc_thr_curve == 1)
        yaw_rate = s.yaw * math.radians(cfg.mpc_man_y_max)
        if landed or math.isnan(self._man_yaw):
            self._man_yaw = yaw_rad
        elif s.throttle > YAW_FROZEN_THROTTLE:
            self._man_yaw = wrap_pi(self._man_yaw + yaw_rate * dt_s)
        if landed and thrust <= cfg.mot_idle_u ** 2:
            return self._out.idle()
        q = shape.tilt_quaternion(s.pitch, s.roll, math.radians(cfg.mpc_man_tilt_max), self._man_yaw)
        return self._out.fill_inner_loop(q, NAN3, min(1.0, max(0.0, thrust)), yaw_rate)

    def _fly_acro(self, s, cfg, landed: bool) -> Setpoint:
        thrust = (s.throttle + 1.0) * 0.5
        if landed and thrust <= cfg.mot_idle_u ** 2:
            return self._out.idle()
        rates = (shape.superexpo(s.roll, cfg.mc_acro_expo, cfg.mc_acro_supexpo) * math.radians(cfg.mc_acro_r_max),
                 shape.superexpo(-s.pitch, cfg.mc_acro_expo, cfg.mc_acro_supexpo) * math.radians(cfg.mc_acro_p_max),
                 shape.superexpo(s.yaw, cfg.mc_acro_expo_y, cfg.mc_acro_supexpoy) * math.radians(cfg.mc_acro_y_max))
        return self._out.fill_inner_loop(NAN4, rates, thrust)


def _stopped(speed_m_s: float, hold_max_m_s: float) -> bool:
    """PX4's lock condition: slower than MPC_HOLD_MAX_* (0: always)."""
    return hold_max_m_s <= 0.0 or abs(speed_m_s) < hold_max_m_s
