"""Gravity: a uniform field of standard acceleration, down along NED z."""

GRAVITY_M_S2 = 9.80665  # m/s^2, standard acceleration of gravity (3rd CGPM 1901; ISO 80000-3)
