"""The rotors' shaft power from momentum theory: what the battery model (battery.py) draws.

Per rotor i with the motor command u_i in [0, 1] (the simulator spins the rotor at w = u w_max and
its thrust is kF w^2, sitl/actuators.py):

    thrust          T_i = kF (u_i w_max)^2                                   N
    ideal power     P_ideal_i = T_i^1.5 / sqrt(2 rho A_i),  A_i = pi r_i^2   W
    shaft power     P_shaft_i = P_ideal_i / FM                               W

P_ideal is the induced power of an actuator disc in hover (momentum theory), FM the figure of
merit, the ratio of that ideal power to the power a real rotor takes for the same thrust
(J. G. Leishman, "Principles of Helicopter Aerodynamics", 2nd ed., Cambridge University Press
2006, ch. 2: momentum theory in hover, the figure of merit). As T ~ u^2, P_ideal_i is
P_ideal_max_i u^3 with P_ideal_max_i its value at u = 1; the density enters as rho^-1/2.

The hover figures come from the allocation's own hover solution (control/allocation.py: zero
torque, thrust equal to the weight), so a tricopter's tilted tail and a T-copter's counter-torque
pair are counted as the controller flies them.

Limits of the model: hover momentum theory for every flight condition (a climb costs more, forward
flight less induced power), no profile-power term apart from FM, one FM for every propeller.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from autopilot.control.allocation import Allocator
from contract.physical_constants import (
    DRY_AIR_GAS_CONSTANT_J_KG_K, ISA_LAPSE_RATE_K_M, ISA_SEA_LEVEL_PRESSURE_PA, ISA_SEA_LEVEL_TEMPERATURE_K,
    STANDARD_GRAVITY_M_S2,
)

# Figure of merit of small multirotor propellers in static thrust: 0.5-0.7 is what thrust-stand
# tests of 8-12 inch propellers give (the low Reynolds numbers of small blades keep them below the
# 0.7-0.8 of full-scale rotors, Leishman ch. 2); 0.6 is the middle of that range.
FIGURE_OF_MERIT = 0.6
SEA_LEVEL_DENSITY_KG_M3 = ISA_SEA_LEVEL_PRESSURE_PA / (DRY_AIR_GAS_CONSTANT_J_KG_K * ISA_SEA_LEVEL_TEMPERATURE_K)
TROPOSPHERE_TOP_M = 11000.0         # m AMSL, end of the ISA troposphere (ICAO Doc 7488)
TROPOSPHERE_BOTTOM_M = -1000.0      # m AMSL, the lowest altitude the density is taken at
_DENSITY_EXPONENT = STANDARD_GRAVITY_M_S2 / (DRY_AIR_GAS_CONSTANT_J_KG_K * ISA_LAPSE_RATE_K_M) - 1.0  # 4.2559
N_CONTROLS = 16                     # HIL_ACTUATOR_CONTROLS.controls[16]


def air_density_kg_m3(alt_amsl_m: float) -> float:
    """ISA troposphere density (kg/m^3) at an altitude AMSL (m): rho0 (T/T0)^(g/(R L) - 1) with
    T = T0 - L h; NaN or infinite: sea level; clamped to [TROPOSPHERE_BOTTOM_M, TROPOSPHERE_TOP_M]."""
    if not math.isfinite(alt_amsl_m):
        return SEA_LEVEL_DENSITY_KG_M3
    h = min(TROPOSPHERE_TOP_M, max(TROPOSPHERE_BOTTOM_M, alt_amsl_m))
    ratio = 1.0 - ISA_LAPSE_RATE_K_M * h / ISA_SEA_LEVEL_TEMPERATURE_K
    return SEA_LEVEL_DENSITY_KG_M3 * ratio ** _DENSITY_EXPONENT


def ideal_power_w(thrust_n: float, radius_m: float, density_kg_m3: float = SEA_LEVEL_DENSITY_KG_M3) -> float:
    """Induced power of an actuator disc of radius_m giving thrust_n in hover (W); 0 for no thrust."""
    if not thrust_n > 0.0:
        return 0.0
    return thrust_n ** 1.5 / math.sqrt(2.0 * density_kg_m3 * math.pi * radius_m * radius_m)


@dataclass(frozen=True)
class RotorPower:
    """The rotors of one airframe as the power model sees them (from_airframe / from_rotors).

    channels:             controls[] index of each rotor's motor
    ideal_power_max_w:    each rotor's ideal power at u = 1, sea-level density (W)
    hover_ideal_power_w:  all rotors together at the hover thrust split, sea-level density (W)
    """
    channels: tuple[int, ...]
    ideal_power_max_w: tuple[float, ...]
    hover_ideal_power_w: float
    figure_of_merit: float = FIGURE_OF_MERIT

    @classmethod
    def from_rotors(cls, channels: Sequence[int], thrust_max_n: Sequence[float], radius_m: Sequence[float],
                    hover_thrust_n: Sequence[float]) -> "RotorPower":
        """From per-rotor figures: motor channel, thrust at u = 1 (N), propeller radius (m), thrust
        at hover (N). ValueError on a bad figure."""
        n = len(channels)
        if not n or not len(thrust_max_n) == len(radius_m) == len(hover_thrust_n) == n:
            raise ValueError(f"rotor power: {n} channels, {len(thrust_max_n)} thrusts, {len(radius_m)} radii, "
                             f"{len(hover_thrust_n)} hover thrusts: one of each per rotor")
        for ch in channels:
            if isinstance(ch, bool) or not isinstance(ch, int) or not 0 <= ch < N_CONTROLS:
                raise ValueError(f"rotor power: motor channel {ch!r} outside controls[0..{N_CONTROLS - 1}]")
        for label, values in (("thrust at full command", thrust_max_n), ("radius", radius_m)):
            for v in values:
                if not (math.isfinite(v) and v > 0.0):
                    raise ValueError(f"rotor power: {label} {v} must be finite and > 0")
        for v in hover_thrust_n:
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"rotor power: hover thrust {v} N must be finite and >= 0")
        return cls(channels=tuple(channels),
                   ideal_power_max_w=tuple(ideal_power_w(t, r) for t, r in zip(thrust_max_n, radius_m)),
                   hover_ideal_power_w=sum(ideal_power_w(t, r) for t, r in zip(hover_thrust_n, radius_m)))

    @classmethod
    def from_airframe(cls, airframe) -> "RotorPower":
        """From an AutopilotAirframe: its motor channels, kF w_max^2, radius_m, and the hover thrust
        of each rotor from the allocation (hover_rotor_thrusts_n)."""
        channel_of = {ch.target: ch.index for ch in airframe.channels if ch.kind == "motor"}
        return cls.from_rotors([channel_of[i] for i in range(len(airframe.rotors))],
                               [r.thrust_max_n for r in airframe.rotors], [r.radius_m for r in airframe.rotors],
                               hover_rotor_thrusts_n(airframe))

    def shaft_power_w(self, controls16: Sequence[float], density_kg_m3: float = SEA_LEVEL_DENSITY_KG_M3) -> float:
        """Total shaft power (W) of the motor commands in controls16 (NaN and u <= 0 draw nothing,
        u > 1 counts as 1)."""
        total = 0.0
        for ch, p_max in zip(self.channels, self.ideal_power_max_w):
            u = controls16[ch]
            if u > 0.0:
                u = 1.0 if u > 1.0 else u
                total += p_max * u * u * u
        return total * self._density_scale(density_kg_m3) / self.figure_of_merit

    def hover_shaft_power_w(self, density_kg_m3: float = SEA_LEVEL_DENSITY_KG_M3) -> float:
        """Shaft power (W) of all rotors at the hover thrust split."""
        return self.hover_ideal_power_w * self._density_scale(density_kg_m3) / self.figure_of_merit

    @staticmethod
    def _density_scale(density_kg_m3: float) -> float:
        return math.sqrt(SEA_LEVEL_DENSITY_KG_M3 / density_kg_m3)


def hover_rotor_thrusts_n(airframe) -> tuple[float, ...]:
    """Each rotor's thrust (N) in hover as the allocation splits the weight (zero torque, servos at
    their trim tilt)."""
    allocator = Allocator(airframe)
    return tuple(float(eta * t_max) for eta, t_max in zip(allocator.hover_eta, allocator.thrust_max_per_rotor_n))
