"""Barometric altitude from static pressure (ISA troposphere, as PX4's sensor_baro / EKF2 use)."""
from __future__ import annotations

import math

from contract.physical_constants import (DRY_AIR_GAS_CONSTANT_J_KG_K, ISA_LAPSE_RATE_K_M, ISA_SEA_LEVEL_PRESSURE_PA,
                                         ISA_SEA_LEVEL_TEMPERATURE_K, STANDARD_GRAVITY_M_S2)


_EXPONENT = DRY_AIR_GAS_CONSTANT_J_KG_K * ISA_LAPSE_RATE_K_M / STANDARD_GRAVITY_M_S2  # 0.190263


def pressure_altitude_m(abs_pressure_hpa: float) -> float:
    """Altitude AMSL (m) of a static pressure (hPa) in the ISA troposphere; NaN if not positive."""
    if not abs_pressure_hpa > 0.0:
        return math.nan
    ratio = abs_pressure_hpa * 100.0 / ISA_SEA_LEVEL_PRESSURE_PA
    return ISA_SEA_LEVEL_TEMPERATURE_K / ISA_LAPSE_RATE_K_M * (1.0 - ratio ** _EXPONENT)
