"""Gravity: a uniform field of standard acceleration, down along NED z."""

from contract.physical_constants import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2


__all__ = ["GRAVITY_M_S2"]
