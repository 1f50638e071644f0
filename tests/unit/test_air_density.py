"""Body drag at the air density of the altitude flown: the compiled ISA density ratio against the
whole standard (sitl/environment/atmosphere.py), and the quadratic drag of a body coasting in
still air scaled by it, closed form."""
from dataclasses import replace

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import PhysicsParams, Vehicle
from sitl.dynamics.air_density import HIGHEST_M, LOWEST_M, air_density_ratio
from sitl.environment.atmosphere import isa

SEA_LEVEL_KG_M3 = isa(0.0).density_kg_m3


@pytest.mark.parametrize("alt_m", [-5000.0, -400.0, 0.0, 488.0, 2000.0, 5500.0, 10999.0, 11000.0, 11001.0,
                                   14000.0, 19999.0, 20000.0])
def test_the_compiled_ratio_is_the_standard_atmosphere(alt_m):
    expected = isa(alt_m).density_kg_m3 / SEA_LEVEL_KG_M3
    got = air_density_ratio(alt_m)
    assert got == pytest.approx(expected, rel=1e-12), f"{alt_m} m: {got!r}, ISA {expected!r}"


def test_altitudes_beyond_the_layers_are_held_at_their_ends():
    assert air_density_ratio(LOWEST_M - 1000.0) == air_density_ratio(LOWEST_M)
    assert air_density_ratio(HIGHEST_M + 30000.0) == air_density_ratio(HIGHEST_M)
    assert air_density_ratio(488.0) == pytest.approx(0.953987, abs=1e-6)   # PX4's SITL home, ISA


def _coasting_drag_n(home_alt_m: float, height_m: float, speed_m_s: float) -> tuple[float, float]:
    """(drag force N, speed m/s) of quad_x coasting north from speed_m_s, rotors stopped, no gravity,
    no wind, quadratic body drag only, height_m above a home at home_alt_m, after one 0.1 ms step
    (the specific force is the one at the end of the step)."""
    airframe = load_airframe("quad_x")
    airframe = replace(airframe, drag_linear_n_s_m=np.zeros(3), drag_quadratic_n_s2_m2=np.array([0.3, 0.3, 0.5]),
                       rotors=tuple(replace(r, inplane_drag_n_s2_m=0.0) for r in airframe.rotors))
    vehicle = Vehicle(airframe, PhysicsParams(ground=False, gravity_m_s2=0.0, gyroscopic=False,
                                              home_alt_m=home_alt_m))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -height_m), vel_ned_m_s=(speed_m_s, 0.0, 0.0))
    vehicle.step_n(1, 1e-4, np.zeros(4))
    truth = vehicle.truth()
    return -float(truth.specific_force_frd_m_s2[0]) * airframe.mass_kg, float(truth.vel_ned_m_s[0])


@pytest.mark.parametrize("home_alt_m, height_m", [(0.0, 0.0), (488.0, 10.0), (2000.0, 500.0), (4000.0, 100.0)])
def test_quadratic_body_drag_follows_the_density_of_the_altitude(home_alt_m, height_m):
    """F = rho(h) / rho0 * D_quad v^2 along the motion: 0.3 N/(m/s)^2 at sea level, ~10 m/s."""
    drag_n, speed_m_s = _coasting_drag_n(home_alt_m, height_m, 10.0)
    ratio = isa(home_alt_m + height_m).density_kg_m3 / SEA_LEVEL_KG_M3
    expected_n = ratio * 0.3 * speed_m_s ** 2
    assert drag_n == pytest.approx(expected_n, rel=1e-9), (
        f"{home_alt_m + height_m:.0f} m: drag {drag_n:.5f} N, closed form {expected_n:.5f} N (rho/rho0 {ratio:.5f})")
