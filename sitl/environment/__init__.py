"""The world around the vehicle: gravity, ISA atmosphere, Earth magnetic field, wind."""

from .atmosphere import IsaState, geopotential_altitude_m, isa
from contract.physical_constants import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2
from .magnetic import HOME_FIELD_NED_GAUSS, HOME_FIELD_SOURCE, magnetic_field_ned_gauss
from .wind import Wind

__all__ = ["GRAVITY_M_S2", "HOME_FIELD_NED_GAUSS", "HOME_FIELD_SOURCE", "IsaState", "Wind",
           "geopotential_altitude_m", "isa", "magnetic_field_ned_gauss"]
