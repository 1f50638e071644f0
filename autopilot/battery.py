"""The simulated LiPo pack: drained by the rotors' shaft power (rotor_power.py) and the avionics.

    battery = Battery(params, RotorPower.from_airframe(airframe))
    battery.maybe_update(t_us, controls16, armed, alt_amsl_m)   # every iteration; steps at 50 Hz sim time
    battery.voltage_v, .current_a, .remaining (0..1), .consumed_mah, .energy_consumed_j, .charge_state,
    .cell_voltage_v, .time_remaining_s, .connected; battery.hover_power_w(density_kg_m3=None)

Model (per update, simulation time):
- Electrical load P = SIM_BAT_P_AVION + (shaft power of the motor commands) / SIM_BAT_EFF while
  armed, SIM_BAT_P_AVION alone when disarmed; the shaft power from momentum theory at the ISA
  density of the vehicle's altitude (rotor_power.py).
- Open-circuit cell voltage linear in the state of charge between BAT1_V_EMPTY and
  BAT1_V_CHARGED (the straight line PX4's battery estimator assumes, lib/battery/battery.cpp);
  terminal voltage V = E - I R with R = n_cells * BAT1_R_INTERNAL and I = P / V, solved exactly
  (V = (E + sqrt(E^2 - 4 P R)) / 2); a load beyond the pack's maximum power E^2 / 4R is capped there.
- The charge drawn over an update is the current held since the last one, times the drain time
  scale (SIM_BAT_DRAIN); the pack never drains below SIM_BAT_MIN_PCT, and raising that floor
  above the charge left refills the pack to it (PX4 battery_simulator: "test regaining capacity").
- The warning level (MAV_BATTERY_CHARGE_STATE) from the remaining fraction against
  BAT_EMERGEN_THR / BAT_CRIT_THR / BAT_LOW_THR with PX4's strict comparisons (battery.cpp
  determineWarning); the commander acts on it (commander/battery_failsafe.py).
- Time remaining as PX4 computes it (battery.cpp computeRemainingTime): the charge left over an
  average current, a first-order filter with a 50 s time constant started at BAT_AVRG_CURRENT
  and updated while armed, divided by the drain time scale (so it counts simulation seconds).

PX4's battery simulator (src/modules/simulation/battery_simulator) drains linearly in time;
this one follows the load. Where its parameters fit they keep their names, with these defaults:
SIM_BAT_DRAIN 0 (PX4 60 s: the pack would empty in a minute, and a physical model drains at its
own pace by default) and SIM_BAT_MIN_PCT 0 (PX4 50 %: PX4's vehicles never reach a battery
failsafe unless it is lowered; here the pack empties, so the failsafes are what stops a flight).
A disarm keeps the charge (PX4's simulator refills the pack): a pack drained to the critical level
refuses the next arming, as a real one would. SIM_BAT_ENABLE 0 turns the model off: no battery is
reported and nothing drains.
"""
from __future__ import annotations

import math
from typing import Sequence

from autopilot.params.definitions import ParamDef
from autopilot.rotor_power import RotorPower, air_density_kg_m3

BATTERY_PERIOD_US = 20_000        # the model steps at 50 Hz of sim time (PX4's battery_status runs at ~100 Hz)
CURRENT_AVERAGE_TAU_S = 50.0      # s, PX4 lib/battery/battery.cpp _current_average_filter_a time constant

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
             "Remaining fraction below which the battery is LOW (PX4 battery module default and range)."),
    ParamDef("BAT_CRIT_THR", 0.07, "norm", 0.05, 0.25,
             "Remaining fraction below which the battery is CRITICAL: COM_LOW_BAT_ACT acts, arming is "
             "refused (PX4 battery module default and range)."),
    ParamDef("BAT_EMERGEN_THR", 0.05, "norm", 0.03, 0.1,
             "Remaining fraction below which the battery is EMERGENCY (PX4 battery module default and range)."),
    ParamDef("BAT_AVRG_CURRENT", 15.0, "A", 0.0, 500.0,
             "Expected current in flight: the start of the average current the time remaining is "
             "computed from (PX4 lib/battery module.yaml default 15 A)."),
    ParamDef("SIM_BAT_EFF", 0.75, "norm", 0.3, 1.0,
             "Motor plus ESC efficiency, shaft power / electrical power; small brushless "
             "motors with their ESC reach 0.7-0.85 near hover (manufacturer thrust-stand tables)."),
    ParamDef("SIM_BAT_P_AVION", 3.0, "W", 0.0, 100.0,
             "Avionics load (flight controller, GPS, radio): a Pixhawk-class controller with GPS "
             "draws about 0.5 A at 5 V (2.5 W, Holybro Pixhawk power specification), plus a radio."),
    ParamDef("SIM_BAT_ENABLE", 1, "bool", 0, 1,
             "Simulated battery on (PX4 battery_simulator_params.c SIM_BAT_ENABLE, default 1); 0: no "
             "battery is reported, nothing drains, no battery check or failsafe.", is_int=True),
    ParamDef("SIM_BAT_DRAIN", 0.0, "s", 0.0, 86400.0,
             "Drain time scale: > 0, the pack drains as fast as a full one would empty in this many "
             "seconds at the airframe's hover power (every draw scaled alike); 0, at its physical "
             "rate. PX4 battery_simulator_params.c: the full-to-empty time of its linear drain, "
             "default 60 s, minimum 1 (here 0: physical by default)."),
    ParamDef("SIM_BAT_MIN_PCT", 0.0, "%", 0.0, 100.0,
             "The simulated pack never drains below this; raising it above the charge left refills "
             "the pack to it (PX4 battery_simulator_params.c, default 50 %; here 0 so the pack can "
             "reach the failsafe levels)."),
)

# MAV_BATTERY_CHARGE_STATE (MAVLink common.xml)
CHARGE_STATE_OK = 1
CHARGE_STATE_LOW = 2
CHARGE_STATE_CRITICAL = 3
CHARGE_STATE_EMERGENCY = 4


class Battery:
    """The pack; the app calls maybe_update() once per control iteration with the motor commands."""

    def __init__(self, params, rotors: RotorPower) -> None:
        if not isinstance(rotors, RotorPower):
            raise TypeError(f"battery: rotors must be a RotorPower, got {type(rotors).__name__}")
        self._rotors = rotors
        self._last_t_us: int | None = None
        self._next_update_us = 0
        self._density_kg_m3 = air_density_kg_m3(math.nan)
        self.consumed_mah = 0.0
        self.forced_empty = False      # an injected battery failure (PX4 battery_simulator: reads empty)
        self.energy_consumed_j = 0.0
        self.current_a = 0.0
        self.apply_params(params)
        self.average_current_a = self._avrg_current_a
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
        self._avrg_current_a = float(params.get("BAT_AVRG_CURRENT"))
        self.connected = bool(int(params.get("SIM_BAT_ENABLE")))
        self._drain_s = float(params.get("SIM_BAT_DRAIN"))
        self._floor = float(params.get("SIM_BAT_MIN_PCT")) / 100.0
        self._keep_above_floor()

    # ------------------------------------------------------------------ state
    @property
    def remaining(self) -> float:
        """State of charge, 0..1 (0 while forced_empty)."""
        if self.forced_empty:
            return 0.0
        return min(1.0, max(0.0, 1.0 - self.consumed_mah / self.capacity_mah))

    @property
    def charge_state(self) -> int:
        """MAV_BATTERY_CHARGE_STATE of the remaining fraction (PX4 battery.cpp determineWarning)."""
        r = self.remaining
        if r < self._emerg:
            return CHARGE_STATE_EMERGENCY
        if r < self._crit:
            return CHARGE_STATE_CRITICAL
        if r < self._low:
            return CHARGE_STATE_LOW
        return CHARGE_STATE_OK

    @property
    def cell_voltage_v(self) -> float:
        """Terminal voltage of one cell (the cells are alike: pack voltage / cells)."""
        return self.voltage_v / self.cell_count

    @property
    def drain_scale(self) -> float:
        """Simulation-time scale of the drain: 1 unless SIM_BAT_DRAIN > 0 (see its ParamDef)."""
        if self._drain_s <= 0.0:
            return 1.0
        return self.full_energy_j / (self.hover_power_w() * self._drain_s)

    def hover_power_w(self, density_kg_m3: float | None = None) -> float:
        """Electrical power of the airframe's hover (avionics + hover shaft power / SIM_BAT_EFF, W) at
        density_kg_m3 (None: the air of the last update)."""
        rho = self._density_kg_m3 if density_kg_m3 is None else density_kg_m3
        return self._p_avionics_w + self._rotors.hover_shaft_power_w(rho) / self._eff

    @property
    def full_energy_j(self) -> float:
        """Energy of a full pack at its mean open-circuit voltage (J)."""
        mean_cell_v = 0.5 * (self._v_full_cell + self._v_empty_cell)
        return self.capacity_mah * 3.6 * self.cell_count * mean_cell_v   # mAh -> A s, times V

    @property
    def time_remaining_s(self) -> float:
        """Simulation seconds until the pack is empty at the average current (PX4 computeRemainingTime)."""
        current_a = max(self.average_current_a, 1e-6) * self.drain_scale
        return self.remaining * self.capacity_mah * 3.6 / current_a     # mAh -> A s

    # ------------------------------------------------------------------ updates
    def maybe_update(self, t_us: int, controls16: Sequence[float], armed: bool, alt_amsl_m: float = math.nan) -> bool:
        """update() when BATTERY_PERIOD_US has passed since the last one (or time went back); True if it ran."""
        if t_us >= self._next_update_us or (self._last_t_us is not None and t_us < self._last_t_us):
            self._next_update_us = t_us + BATTERY_PERIOD_US
            self.update(t_us, controls16, armed, alt_amsl_m)
            return True
        return False

    def update(self, t_us: int, controls16: Sequence[float], armed: bool, alt_amsl_m: float = math.nan) -> None:
        """Draw the charge of the interval since the last update (at the current held over it),
        then set voltage and current for the load given now. alt_amsl_m: the vehicle's altitude
        (NaN: sea level), for the air density."""
        dt_s = 0.0
        if self._last_t_us is not None and t_us > self._last_t_us:
            dt_s = (t_us - self._last_t_us) * 1e-6
        self._last_t_us = t_us
        if not self.connected:
            return
        self._density_kg_m3 = air_density_kg_m3(alt_amsl_m)
        if dt_s > 0.0:
            self._draw(dt_s)
            if armed:
                self._average_current(dt_s)
        self.voltage_v, self.current_a = self._terminal(self.load_power_w(controls16, armed))

    def load_power_w(self, controls16: Sequence[float], armed: bool) -> float:
        """Electrical load (W) of these motor commands: avionics, plus the motors while armed."""
        p = self._p_avionics_w
        if armed:
            p += self._rotors.shaft_power_w(controls16, self._density_kg_m3) / self._eff
        return p

    def _draw(self, dt_s: float) -> None:
        scale = self.drain_scale
        drawn_mah = self.current_a * dt_s * scale / 3.6                 # A s -> mAh
        room_mah = max(0.0, (1.0 - self._floor) * self.capacity_mah - self.consumed_mah)
        if drawn_mah > room_mah:                                          # at the floor: draw only down to it
            fraction = room_mah / drawn_mah
            drawn_mah, dt_s = room_mah, dt_s * fraction
        self.consumed_mah += drawn_mah
        self.energy_consumed_j += self.voltage_v * self.current_a * dt_s * scale

    def _average_current(self, dt_s: float) -> None:
        """PX4's AlphaFilter with CURRENT_AVERAGE_TAU_S, reset to BAT_AVRG_CURRENT when not usable."""
        if not (math.isfinite(self.average_current_a) and self.average_current_a > 1e-6):
            self.average_current_a = self._avrg_current_a
        alpha = dt_s / (dt_s + CURRENT_AVERAGE_TAU_S)
        self.average_current_a += alpha * (max(self.current_a, 0.0) - self.average_current_a)

    def _keep_above_floor(self) -> None:
        self.consumed_mah = min(self.consumed_mah, (1.0 - self._floor) * self.capacity_mah)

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
