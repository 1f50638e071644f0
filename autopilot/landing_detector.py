"""Multicopter land detector, PX4-like: ground contact -> maybe landed -> landed.

Follows the stages of PX4's MulticopterLandDetector (PX4 docs, advanced_config/land_detector.md):
each stage holds the conditions of the previous one plus tighter ones, each must hold for a third
of LNDMC_TRIG_TIME before the stage is entered, and any failing condition drops the stage at once.

- ground contact: vertical speed below LNDMC_Z_VEL_MAX, horizontal speed below LNDMC_XY_VEL_MAX,
  collective thrust below THR_MIN + (THR_HOVER - THR_MIN) * 0.3 (0.6 when the hover thrust is
  estimated), and, under climb-rate control and until landed, a commanded descent faster than
  1.1 * LNDMC_Z_VEL_MAX.
- maybe landed: ground contact, roll/pitch rate norm below LNDMC_ROT_MAX, thrust below
  THR_MIN + (THR_HOVER - THR_MIN) * 0.1, and no free fall.
- landed: maybe landed for another third of LNDMC_TRIG_TIME.

A disarmed vehicle is landed. Time is simulation time in microseconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.commander_params import CommanderConfig

# Thrust fractions of the range THR_MIN..THR_HOVER (PX4 docs, land_detector.md, "MC Land Detector States")
GROUND_CONTACT_THRUST_FRACTION = 0.3
GROUND_CONTACT_THRUST_FRACTION_HOVER_ESTIMATED = 0.6
MAYBE_LANDED_THRUST_FRACTION = 0.1
# A descent intent is a commanded downward speed above this multiple of LNDMC_Z_VEL_MAX
# (PX4 MulticopterLandDetector: in_descend when vz setpoint >= 1.1 * LNDMC_Z_VEL_MAX)
DESCEND_INTENT_FACTOR = 1.1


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
               thrust: float, thrust_model: ThrustModel, vz_setpoint_down_m_s: float) -> bool:
        """One detector step; returns `landed`.

        vel_ned_m_s: estimated velocity (NED, m/s); omega_frd_rad_s: body rates (FRD, rad/s);
        specific_force_frd_m_s2: accelerometer reading (FRD, m/s^2); thrust: collective thrust
        command (0..1); vz_setpoint_down_m_s: commanded vertical speed, positive down; 0 when the
        navigator holds an altitude, nan when it does not control the climb rate (idle on ground).
        """
        cfg = self._config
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

    def _ground_contact_conditions(self, vel_ned_m_s, thrust: float, model: ThrustModel,
                                   vz_setpoint_down_m_s: float) -> bool:
        cfg = self._config
        vn, ve, vd = vel_ned_m_s[0], vel_ned_m_s[1], vel_ned_m_s[2]
        if not abs(vd) < cfg.lndmc_z_vel_max:
            return False
        if not math.hypot(vn, ve) < cfg.lndmc_xy_vel_max:
            return False
        fraction = (GROUND_CONTACT_THRUST_FRACTION_HOVER_ESTIMATED if model.hover_estimated
                    else GROUND_CONTACT_THRUST_FRACTION)
        if not thrust < _thrust_threshold(model, fraction):
            return False
        # Under climb-rate control, ground contact needs a commanded descent until landed
        # (PX4 MulticopterLandDetector::_get_ground_contact_state).
        climb_rate_controlled = not math.isnan(vz_setpoint_down_m_s)
        if (climb_rate_controlled and not (self._maybe_landed.state or self._landed.state)
                and not vz_setpoint_down_m_s >= DESCEND_INTENT_FACTOR * cfg.lndmc_z_vel_max):
            return False
        return True

    def _maybe_landed_conditions(self, omega_frd_rad_s, thrust: float, model: ThrustModel) -> bool:
        if not math.hypot(omega_frd_rad_s[0], omega_frd_rad_s[1]) < math.radians(self._config.lndmc_rot_max):
            return False
        return thrust < _thrust_threshold(model, MAYBE_LANDED_THRUST_FRACTION)


def _thrust_threshold(model: ThrustModel, fraction: float) -> float:
    return model.minimum + (model.hover - model.minimum) * fraction


def _norm3(v) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
