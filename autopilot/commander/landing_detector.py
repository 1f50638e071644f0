"""Multicopter land detector, PX4-like: ground contact -> maybe landed -> landed.

Follows the stages of PX4's MulticopterLandDetector (PX4 docs, advanced_config/land_detector.md):
each stage holds the conditions of the previous one plus tighter ones, each must hold for a third
of LNDMC_TRIG_TIME before the stage is entered, and any failing condition drops the stage at once.

- no vertical movement: |v_down| or |z_deriv| below LNDMC_Z_VEL_MAX (2.5x that once landed), where
  z_deriv is the rate of the estimated height over Z_DERIV_WINDOW_US (PX4 uses its estimator's
  z_deriv the same way: "less affected by biased velocity": an unseen touchdown impulse leaves
  the velocity estimate descending for seconds while the position estimate stops at once);
- no horizontal movement: horizontal speed below LNDMC_XY_VEL_MAX;
- ground contact: no movement, and either the vehicle "hit the ground" (a descent faster than
  1.1 LNDMC_Z_VEL_MAX commanded, no vertical movement: PX4 v1.10 hit_ground) or low thrust
  (below THR_MIN + (THR_HOVER - THR_MIN) * 0.3, 0.6 when the hover thrust is estimated) with,
  under climb-rate control and until landed, that commanded descent (PX4 v1.14).
- maybe landed: ground contact, roll/pitch rate norm below LNDMC_ROT_MAX (2.5x once landed),
  thrust below THR_MIN + (THR_HOVER - THR_MIN) * 0.1, and no free fall.
- landed: maybe landed for another third of LNDMC_TRIG_TIME.

The navigator idles the motors at ground contact in a landing (PX4 v1.10
limit_thrust_during_landing: "we set thrust to zero, this will help to decide if we are actually
landed or not"), so the thrust condition of maybe landed follows within a step.

A disarmed vehicle is landed. Time is simulation time in microseconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.commander.params import CommanderConfig

# Thrust fractions of the range THR_MIN..THR_HOVER (PX4 docs, land_detector.md, "MC Land Detector States")
GROUND_CONTACT_THRUST_FRACTION = 0.3
GROUND_CONTACT_THRUST_FRACTION_HOVER_ESTIMATED = 0.6
MAYBE_LANDED_THRUST_FRACTION = 0.1
# A descent intent is a commanded downward speed above this multiple of LNDMC_Z_VEL_MAX
# (PX4 MulticopterLandDetector: in_descend when vz setpoint >= 1.1 * LNDMC_Z_VEL_MAX)
DESCEND_INTENT_FACTOR = 1.1
# Once landed, the vertical speed and rotation limits widen by this factor, so propeller spin-up
# or estimator noise on the ground is no false takeoff (PX4 MulticopterLandDetector, 2.5f).
LANDED_WIDENING = 2.5
# z_deriv: height change over this window of sim time (our choice: long enough that the position
# estimate's centimetre noise stays well below LNDMC_Z_VEL_MAX, short against a 1 s trigger).
Z_DERIV_WINDOW_US = 300_000


class Hysteresis:
    """Boolean that becomes true only after its input held true for rise_us; drops at once."""

    __slots__ = ("rise_us", "state", "_true_since_us")

    def __init__(self, rise_us: int, state: bool = False) -> None:
        self.rise_us = int(rise_us)
        self.state = state
        self._true_since_us = -1

    def update(self, t_us: int, value: bool) -> bool:
        if not value:
            self.state = False
            self._true_since_us = -1
        else:
            if self._true_since_us < 0:
                self._true_since_us = t_us
            if not self.state and t_us - self._true_since_us >= self.rise_us:
                self.state = True
        return self.state

    def force(self, state: bool, t_us: int) -> None:
        self.state = state
        self._true_since_us = t_us if state else -1


@dataclass
class ThrustModel:
    """Normalised thrust levels the thresholds are built from (0..1 of full collective thrust)."""
    hover: float                 # hover thrust
    minimum: float               # minimum thrust in flight
    hover_estimated: bool        # True when hover is an online estimate (PX4 uses a wider band)


class LandDetector:
    """Call update() once per iteration; read landed / maybe_landed / ground_contact / freefall."""

    def __init__(self, config: CommanderConfig) -> None:
        self._pd_ring_m = [math.nan] * 32          # estimated down position at past updates, m
        self._pd_ring_us = [0] * 32
        self._pd_head = -1
        self.z_deriv_m_s = math.nan                # height rate over Z_DERIV_WINDOW_US, down positive
        self._ground_contact = Hysteresis(0, state=True)
        self._maybe_landed = Hysteresis(0, state=True)
        self._landed = Hysteresis(0, state=True)
        self._freefall = Hysteresis(0)
        self.landed = True
        self.maybe_landed = True
        self.ground_contact = True
        self.freefall = False
        self.apply_config(config)

    def apply_config(self, config: CommanderConfig) -> None:
        self._config = config
        stage_us = int(round(config.lndmc_trig_time * 1e6 / 3.0))
        self._ground_contact.rise_us = stage_us
        self._maybe_landed.rise_us = stage_us
        self._landed.rise_us = stage_us
        self._freefall.rise_us = int(round(config.lndmc_ffall_ttri * 1e6))

    def update(self, t_us: int, armed: bool, vel_ned_m_s, omega_frd_rad_s, specific_force_frd_m_s2,
               thrust: float, thrust_model: ThrustModel, vz_setpoint_down_m_s: float,
               pos_down_m: float = math.nan) -> bool:
        """One detector step; returns `landed`.

        vel_ned_m_s: estimated velocity (NED, m/s); omega_frd_rad_s: body rates (FRD, rad/s);
        specific_force_frd_m_s2: accelerometer reading (FRD, m/s^2); thrust: collective thrust
        command (0..1); vz_setpoint_down_m_s: commanded vertical speed, positive down; 0 when the
        navigator holds an altitude, nan when it does not control the climb rate (idle on ground);
        pos_down_m: estimated down position (m), for z_deriv (NaN: not available).
        """
        cfg = self._config
        self._update_z_deriv(t_us, pos_down_m)
        self.freefall = self._freefall.update(t_us, _norm3(specific_force_frd_m_s2) < cfg.lndmc_ffall_thr)
        if not armed:
            # A disarmed vehicle is on the ground: every stage is held true (PX4 LandDetector).
            for h in (self._ground_contact, self._maybe_landed, self._landed):
                h.force(True, t_us)
            self.ground_contact = self.maybe_landed = self.landed = True
            return True
        self.ground_contact = self._ground_contact.update(
            t_us, self._ground_contact_conditions(vel_ned_m_s, thrust, thrust_model, vz_setpoint_down_m_s))
        self.maybe_landed = self._maybe_landed.update(
            t_us, self.ground_contact and not self.freefall
            and self._maybe_landed_conditions(omega_frd_rad_s, thrust, thrust_model))
        self.landed = self._landed.update(t_us, self.maybe_landed)
        return self.landed

    def _update_z_deriv(self, t_us: int, pos_down_m: float) -> None:
        """Keep the height estimate (one sample per Z_DERIV_WINDOW_US / 16 of sim time, whatever
        the call rate); z_deriv against the newest kept sample at least Z_DERIV_WINDOW_US old."""
        ring_m, ring_us = self._pd_ring_m, self._pd_ring_us
        n = len(ring_m)
        head = self._pd_head
        self.z_deriv_m_s = math.nan
        if math.isnan(pos_down_m):
            self._pd_head = -1                      # no height: start over
            return
        if head < 0 or t_us - ring_us[head] >= Z_DERIV_WINDOW_US // 16 or t_us < ring_us[head]:
            if head >= 0 and t_us < ring_us[head]:
                head = -1                           # time went back: start over
            if head < 0:
                for k in range(n):
                    ring_m[k] = math.nan            # a fresh start: forget older samples
            self._pd_head = head = (head + 1) % n
            ring_m[head] = pos_down_m
            ring_us[head] = t_us
        for back in range(n):
            k = (head - back) % n
            age_us = t_us - ring_us[k]
            if math.isnan(ring_m[k]):
                return
            if age_us >= Z_DERIV_WINDOW_US:
                self.z_deriv_m_s = (pos_down_m - ring_m[k]) / (age_us * 1e-6)
                return

    def _vertical_movement(self, vd: float) -> bool:
        """PX4: moving vertically unless |vz| or |z_deriv| is below the limit."""
        limit = self._config.lndmc_z_vel_max * (LANDED_WIDENING if self._landed.state else 1.0)
        return not (abs(vd) < limit or abs(self.z_deriv_m_s) < limit)

    def _ground_contact_conditions(self, vel_ned_m_s, thrust: float, model: ThrustModel,
                                   vz_setpoint_down_m_s: float) -> bool:
        cfg = self._config
        vn, ve, vd = vel_ned_m_s[0], vel_ned_m_s[1], vel_ned_m_s[2]
        if self._vertical_movement(vd):
            return False
        if not math.hypot(vn, ve) < cfg.lndmc_xy_vel_max:
            return False
        in_descend = vz_setpoint_down_m_s >= DESCEND_INTENT_FACTOR * cfg.lndmc_z_vel_max   # NaN: False
        if in_descend:
            return True          # commanded down, not moving down: hit the ground (PX4 v1.10 hit_ground)
        fraction = (GROUND_CONTACT_THRUST_FRACTION_HOVER_ESTIMATED if model.hover_estimated
                    else GROUND_CONTACT_THRUST_FRACTION)
        if not thrust < _thrust_threshold(model, fraction):
            return False
        # Under climb-rate control, low thrust counts only with a commanded descent until landed
        # (PX4 MulticopterLandDetector::_get_ground_contact_state).
        climb_rate_controlled = not math.isnan(vz_setpoint_down_m_s)
        return not climb_rate_controlled or self._maybe_landed.state or self._landed.state

    def _maybe_landed_conditions(self, omega_frd_rad_s, thrust: float, model: ThrustModel) -> bool:
        limit = math.radians(self._config.lndmc_rot_max) * (LANDED_WIDENING if self._landed.state else 1.0)
        if not math.hypot(omega_frd_rad_s[0], omega_frd_rad_s[1]) < limit:
            return False
        return thrust < _thrust_threshold(model, MAYBE_LANDED_THRUST_FRACTION)


def _thrust_threshold(model: ThrustModel, fraction: float) -> float:
    return model.minimum + (model.hover - model.minimum) * fraction


def _norm3(v) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
