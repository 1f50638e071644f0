"""International Standard Atmosphere (ICAO Doc 7488/3; identical to the U.S. Standard
Atmosphere 1976 below 86 km geometric): pressure, temperature and density from altitude.

Geometric altitude z (above mean sea level) becomes geopotential altitude
h = r0 z / (r0 + z); the temperature is piecewise linear in h with the lapse rates below, and
the pressure follows the hydrostatic equation layer by layer:
    lapse L != 0:  p = p_b (T_b / T)^(g0 / (R L))
    lapse L == 0:  p = p_b exp(-g0 (h - h_b) / (R T_b))
"""

from __future__ import annotations

import math
from typing import NamedTuple

from contract.physical_constants import ISA_SEA_LEVEL_PRESSURE_PA, ISA_SEA_LEVEL_TEMPERATURE_K
from contract.physical_constants import STANDARD_GRAVITY_M_S2 as G0_M_S2

R_AIR_J_KG_K = 8.31432 / 0.0289644  # J/(kg K): R* 8.31432 J/(mol K) / M0 0.0289644 kg/mol (USSA 1976)
EARTH_RADIUS_GEOPOTENTIAL_M = 6356766.0  # m, r0 of the geopotential conversion (USSA 1976)
SEA_LEVEL_TEMPERATURE_K = ISA_SEA_LEVEL_TEMPERATURE_K  # K (ICAO / USSA 1976, contract/physical_constants.py)
SEA_LEVEL_PRESSURE_PA = ISA_SEA_LEVEL_PRESSURE_PA  # Pa (ICAO / USSA 1976, contract/physical_constants.py)

# (base geopotential altitude m, lapse rate K/m) of each layer (USSA 1976 Table 4)
_LAYERS = (
    (-5000.0, -0.0065),  # troposphere (the standard extends its gradient down to -5 km)
    (11000.0, 0.0),
    (20000.0, 0.001),
    (32000.0, 0.0028),
    (47000.0, 0.0),
    (51000.0, -0.0028),
    (71000.0, -0.002),
)
TOP_GEOPOTENTIAL_M = 84852.0  # m, upper end of the last layer (86 km geometric)
MIN_ALTITUDE_M = -5000.0  # m geometric, lower end accepted
MAX_ALTITUDE_M = 86000.0  # m geometric, upper end accepted


class IsaState(NamedTuple):
    pressure_pa: float
    temperature_k: float
    density_kg_m3: float


def geopotential_altitude_m(alt_m: float) -> float:
    """Geopotential altitude (m') for a geometric altitude above mean sea level (m)."""
    return EARTH_RADIUS_GEOPOTENTIAL_M * alt_m / (EARTH_RADIUS_GEOPOTENTIAL_M + alt_m)


def _layer_bases() -> tuple[tuple[float, float, float, float], ...]:
    """(h_base, lapse, T_base, p_base) per layer, integrated upward from sea level."""
    t0 = SEA_LEVEL_TEMPERATURE_K
    lapse0 = _LAYERS[0][1]
    h_first = _LAYERS[0][0]
    t_first = t0 + lapse0 * h_first
    p_first = _pressure_in_layer(SEA_LEVEL_PRESSURE_PA, t0, lapse0, 0.0, h_first)
    bases = []
    h_b, t_b, p_b = h_first, t_first, p_first
    for k, (h_layer, lapse) in enumerate(_LAYERS):
        if k > 0:
            prev_lapse = _LAYERS[k - 1][1]
            p_b = _pressure_in_layer(p_b, t_b, prev_lapse, h_b, h_layer)
            t_b = t_b + prev_lapse * (h_layer - h_b)
            h_b = h_layer
        bases.append((h_b, lapse, t_b, p_b))
    return tuple(bases)


def _pressure_in_layer(p_b: float, t_b: float, lapse: float, h_b: float, h: float) -> float:
    if lapse == 0.0:
        return p_b * math.exp(-G0_M_S2 * (h - h_b) / (R_AIR_J_KG_K * t_b))
    t = t_b + lapse * (h - h_b)
    return p_b * (t_b / t) ** (G0_M_S2 / (R_AIR_J_KG_K * lapse))


_BASES = _layer_bases()


def isa(alt_m: float) -> IsaState:
    """Standard pressure (Pa), temperature (K) and density (kg/m^3) at a geometric altitude (m)."""
    if not isinstance(alt_m, (int, float)) or isinstance(alt_m, bool):
        raise TypeError(f"isa: alt_m must be a number, got {alt_m!r}")
    if not MIN_ALTITUDE_M <= alt_m <= MAX_ALTITUDE_M:
        raise ValueError(f"isa: alt_m must lie in [{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}] m, "
                         f"got {alt_m!r}")
    h = geopotential_altitude_m(float(alt_m))
    layer = _BASES[0]
    for candidate in _BASES:
        if h >= candidate[0]:
            layer = candidate
    h_b, lapse, t_b, p_b = layer
    temperature = t_b + lapse * (h - h_b)
    pressure = _pressure_in_layer(p_b, t_b, lapse, h_b, h)
    return IsaState(pressure, temperature, pressure / (R_AIR_J_KG_K * temperature))
