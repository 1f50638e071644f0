"""The air density body drag sees, as a fraction of ISA sea level, inside the compiled step.

The International Standard Atmosphere's density (sitl/environment/atmosphere.py has the whole
standard; ICAO Doc 7488/3, U.S. Standard Atmosphere 1976) in its first two layers, where
multirotors fly: geopotential altitude h = r0 z / (r0 + z); the troposphere (lapse L = 6.5 K/km
up to 11 km) gives rho / rho0 = (T / T0)^(g0 / (R L) - 1) with T = T0 - L h; above it the
isothermal layer (216.65 K up to 20 km) decays as exp(-g0 (h - 11 km) / (R T11)). Altitudes
outside -5 km .. 20 km are held at those ends. tests/unit/test_air_density.py checks it against
the full standard.
"""
from __future__ import annotations

import math

from numba import njit

from ..environment.atmosphere import EARTH_RADIUS_GEOPOTENTIAL_M, R_AIR_J_KG_K, SEA_LEVEL_TEMPERATURE_K
from contract.physical_constants import ISA_LAPSE_RATE_K_M, STANDARD_GRAVITY_M_S2
from .jit import JIT

TROPOPAUSE_M = 11000.0        # geopotential m, top of the troposphere (USSA 1976 Table 4)
LOWEST_M = -5000.0            # geometric m, the standard's lower end
HIGHEST_M = 20000.0           # geometric m, the top of the isothermal layer used here
_T0 = SEA_LEVEL_TEMPERATURE_K
_T11 = SEA_LEVEL_TEMPERATURE_K - ISA_LAPSE_RATE_K_M * TROPOPAUSE_M     # 216.65 K
_EXPONENT = STANDARD_GRAVITY_M_S2 / (R_AIR_J_KG_K * ISA_LAPSE_RATE_K_M) - 1.0
_RATIO_11 = (_T11 / _T0) ** _EXPONENT
_SCALE_11_M = R_AIR_J_KG_K * _T11 / STANDARD_GRAVITY_M_S2                # m, isothermal scale height


@njit(**JIT)
def air_density_ratio(alt_m):
    """ISA density at alt_m (geometric, m above mean sea level) over ISA sea-level density."""
    z = min(max(alt_m, LOWEST_M), HIGHEST_M)
    h = EARTH_RADIUS_GEOPOTENTIAL_M * z / (EARTH_RADIUS_GEOPOTENTIAL_M + z)
    if h <= TROPOPAUSE_M:
        return ((_T0 - ISA_LAPSE_RATE_K_M * h) / _T0) ** _EXPONENT
    return _RATIO_11 * math.exp(-(h - TROPOPAUSE_M) / _SCALE_11_M)
