"""A simple battery model: a LiPo pack drained by the motors and the avionics.

Model (per update, sim time):
- State of charge soc = 1 - consumed / capacity, integrated from the current.
- Open-circuit cell voltage linear in soc between BAT1_V_EMPTY and BAT1_V_CHARGED (the same
  straight line PX4's battery estimator assumes, so remaining % from voltage agrees).
- Electrical load P = SIM_BAT_P_AVION + sum_i P_max_i * u_i^3 / SIM_BAT_EFF while armed,
  where u_i in [0, 1] is motor i's command (rotor speed w = u * w_max, so shaft power
  kM w^3 = P_max u^3 with P_max = kM w_max^3), and SIM_BAT_P_AVION alone when disarmed.
- Terminal voltage V = E - I R with R = n_cells * BAT1_R_INTERNAL and I = P / V, solved
  exactly (V = (E + sqrt(E^2 - 4 P R)) / 2); a load beyond the pack's maximum power E^2 / 4R
  is capped there.
"""
from __future__ import annotations

import math
from typing import Sequence

from autopilot.params.definitions import ParamDef

PARAMS = (
    ParamDef("BAT1_CAPACITY", 5100.0, "mAh", 100.0, 100000.0,
             "Pack capacity. Default: the 3S 5100 mAh LiPo of the 3DR Iris (3DR Iris+ specification)."),
    ParamDef("BAT1_N_CELLS", 3, "", 1, 16,
             "Cells in series. Default 3S as on the 3DR Iris.", is_int=True),
    ParamDef("BAT1_V_CHARGED", 4.05, "V", 3.0, 4.35,
             "Cell voltage when full, under mild load (PX4 battery module default 4.05 V)."),
    ParamDef("BAT1_V_EMPTY", 3.6, "V", 2.8, 4.0,
             "Cell voltage when empty, under load (PX4 battery module default 3.6 V)."),
    ParamDef("BAT1_R_INTERNAL", 0.005, "Ohm", 0.0, 0.2,
             "Internal resistance per cell; 3-10 mOhm is typical for a 5 Ah LiPo cell (manufacturer "
             "datasheets). PX4's range; PX4's -1 (estimate online) has no meaning for a model."),
    ParamDef("BAT_LOW_THR", 0.15, "norm", 0.12, 0.5,
             "Remaining fraction reported as LOW (PX4 default and range)."),
    ParamDef("BAT_CRIT_THR", 0.07, "norm", 0.05, 0.25,
             "Remaining fraction reported as CRITICAL (PX4 default and range)."),
    ParamDef("BAT_EMERGEN_THR", 0.05, "norm", 0.03, 0.1,
             "Remaining fraction reported as EMERGENCY (PX4 default and range)."),
    ParamDef("SIM_BAT_EFF", 0.75, "norm", 0.3, 1.0,
             "Motor plus ESC efficiency, shaft power / electrical power; small brushless "
             "motors with their ESC reach 0.7-0.85 near hover (manufacturer thrust-stand tables)."),
    ParamDef("SIM_BAT_P_AVION", 3.0, "W", 0.0, 100.0,
             "Avionics load (flight controller, GPS, radio): a Pixhawk-class controller with GPS "
             "draws about 0.5 A at 5 V (2.5 W, Holybro Pixhawk power specification), plus a radio."),
)

# MAV_BATTERY_CHARGE_STATE (MAVLink common.xml)
CHARGE_STATE_OK = 1
CHARGE_STATE_LOW = 2
CHARGE_STATE_CRITICAL = 3
CHARGE_STATE_EMERGENCY = 4


def motor_max_power_w(km_nm_s2: float, w_max_rad_s: float) -> float:
    """Shaft power of a rotor at full speed: drag torque kM w^2 times w."""
    return km_nm_s2 * w_max_rad_s ** 3


class Battery:
    """The pack; the app calls update() once per control iteration with the motor commands.

    motor_channels:     index in controls[16] of each motor
    motor_max_power_w:  shaft power of each motor at u = 1 (see motor_max_power_w())
    """

    def __init__(self, params, motor_channels: Sequence[int], motor_max_power_w: Sequence[float]) -> None:
        if len(motor_channels) != len(motor_max_power_w):
            raise ValueError(
                f"battery: {len(motor_channels)} motor channels but {len(motor_max_power_w)} motor powers"
            )
        for ch in motor_channels:
            if not 0 <= ch < 16:
                raise ValueError(f"battery: motor channel {ch} outside controls[0..15]")
        for p in motor_max_power_w:
            if not (math.isfinite(p) and p >= 0.0):
                raise ValueError(f"battery: motor power {p} W must be finite and >= 0")
        self._channels = tuple(int(c) for c in motor_channels)
        self._p_max_w = tuple(float(p) for p in motor_max_power_w)
        self.apply_params(params)
        self._last_t_us: int | None = None
        self.consumed_mah = 0.0
        self.energy_consumed_j = 0.0
        self.current_a = 0.0
        self.voltage_v = self._open_circuit_v()

    def apply_params(self, params) -> None:
        self.capacity_mah = float(params.get("BAT1_CAPACITY"))
        self.cell_count = int(params.get("BAT1_N_CELLS"))
        self._v_full_cell = float(params.get("BAT1_V_CHARGED"))
        self._v_empty_cell = float(params.get("BAT1_V_EMPTY"))
        self._r_pack_ohm = self.cell_count * float(params.get("BAT1_R_INTERNAL"))
        self._eff = float(params.get("SIM_BAT_EFF"))
        self._p_avionics_w = float(params.get("SIM_BAT_P_AVION"))
        self._low = float(params.get("BAT_LOW_THR"))
        self._crit = float(params.get("BAT_CRIT_THR"))
        self._emerg = float(params.get("BAT_EMERGEN_THR"))

    @property
    def remaining(self) -> float:
        """State of charge, 0..1."""
        return min(1.0, max(0.0, 1.0 - self.consumed_mah / self.capacity_mah))

    @property
    def charge_state(self) -> int:
        r = self.remaining
        if r <= self._emerg:
            return CHARGE_STATE_EMERGENCY
        if r <= self._crit:
            return CHARGE_STATE_CRITICAL
        if r <= self._low:
            return CHARGE_STATE_LOW
        return CHARGE_STATE_OK

    def load_power_w(self, controls16: Sequence[float], armed: bool) -> float:
        p = self._p_avionics_w
        if armed:
            for ch, p_max in zip(self._channels, self._p_max_w):
                u = controls16[ch]
                if u > 0.0:  # NaN and negative commands draw nothing
                    u = 1.0 if u > 1.0 else u
                    p += p_max * u * u * u / self._eff
        return p

    def update(self, t_us: int, controls16: Sequence[float], armed: bool) -> None:
        """Draw the charge of the interval since the last update (at the current held over it),
        then set voltage and current for the load given now."""
        if self._last_t_us is not None and t_us > self._last_t_us:
            dt_s = (t_us - self._last_t_us) * 1e-6
            self.consumed_mah += self.current_a * dt_s / 3.6   # A s -> mAh
            self.energy_consumed_j += self.voltage_v * self.current_a * dt_s
        self._last_t_us = t_us
        self.voltage_v, self.current_a = self._terminal(self.load_power_w(controls16, armed))

    def _open_circuit_v(self) -> float:
        cell = self._v_empty_cell + (self._v_full_cell - self._v_empty_cell) * self.remaining
        return self.cell_count * cell

    def _terminal(self, power_w: float) -> tuple[float, float]:
        e = self._open_circuit_v()
        r = self._r_pack_ohm
        if r <= 0.0:
            return e, power_w / e
        disc = e * e - 4.0 * power_w * r
        v = 0.5 * (e + math.sqrt(disc)) if disc > 0.0 else 0.5 * e   # capped at max power
        return v, (e - v) / r
