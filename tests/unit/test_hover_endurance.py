"""Hover power and endurance of the packaged airframes on their packs, from the airframe data
(thrust = weight, momentum theory, autopilot/rotor_power.py) and the battery model.

A 3DR Iris+ is specified for 16-22 min of hover on its 3S 5100 mAh pack; a real Iris draws about
190 W in hover. The endurance counted here is the time to the critical level (BAT_CRIT_THR), where
the battery failsafe acts.
"""
import math

import pytest

from autopilot.airframe import list_autopilot_airframes, load_autopilot_airframe
from autopilot.battery import CHARGE_STATE_CRITICAL, Battery
from autopilot.params.definitions import all_param_defs
from autopilot.params.store import ParamStore
from autopilot.rotor_power import FIGURE_OF_MERIT, SEA_LEVEL_DENSITY_KG_M3, RotorPower, air_density_kg_m3, \
    hover_rotor_thrusts_n
from contract.physical_constants import STANDARD_GRAVITY_M_S2

HOME_ALT_M = 488.0                     # m AMSL, PX4 SITL default home (sitl/geo.py DEFAULT_HOME)
QUAD_X_POWER_W = (150.0, 250.0)        # brief: a real Iris hovers on ~190 W
QUAD_X_ENDURANCE_MIN = (10.0, 22.0)    # brief: ~15 min; 3DR Iris+ specification 16-22 min
ANY_ENDURANCE_MIN = (5.0, 40.0)        # what battery multirotors of these sizes hover for
STEP_US = 20_000                       # the battery's own 50 Hz


def _battery(name: str) -> tuple[Battery, ParamStore, object]:
    airframe = load_autopilot_airframe(name)
    params = ParamStore(all_param_defs(), None, airframe.param_overrides)
    return Battery(params, RotorPower.from_airframe(airframe)), params, airframe


def _analytic_endurance_s(battery: Battery, params: ParamStore, density_kg_m3: float) -> float:
    """Energy from full down to BAT_CRIT_THR at the mean open-circuit voltage of that range, over the
    hover power (the I R loss left out)."""
    crit = params.get("BAT_CRIT_THR")
    v_full, v_empty = params.get("BAT1_V_CHARGED"), params.get("BAT1_V_EMPTY")
    mean_cell_v = v_empty + (v_full - v_empty) * (1.0 + crit) / 2.0
    energy_j = params.get("BAT1_CAPACITY") * 3.6 * (1.0 - crit) * params.get("BAT1_N_CELLS") * mean_cell_v
    return energy_j / battery.hover_power_w(density_kg_m3)


def _simulated_endurance_s(battery: Battery, airframe, alt_m: float) -> float:
    """Hover commands (u = sqrt(T / kF) / w_max per rotor) until the pack reports CRITICAL."""
    controls = [0.0] * 16
    channel_of = {ch.target: ch.index for ch in airframe.channels if ch.kind == "motor"}
    for i, (rotor, thrust_n) in enumerate(zip(airframe.rotors, hover_rotor_thrusts_n(airframe))):
        controls[channel_of[i]] = math.sqrt(thrust_n / rotor.kf_n_s2) / rotor.w_max_rad_s
    t_us = 0
    while battery.charge_state < CHARGE_STATE_CRITICAL:
        battery.update(t_us, controls, armed=True, alt_amsl_m=alt_m)
        t_us += STEP_US
        assert t_us < 3600e6, "no critical level within an hour of hover"
    return t_us * 1e-6


def test_quad_x_hover_power_from_the_airframe_matches_the_closed_form():
    airframe = load_autopilot_airframe("quad_x")
    per_rotor_n = airframe.mass_kg * STANDARD_GRAVITY_M_S2 / 4      # symmetric quad: the weight shared evenly
    thrusts = hover_rotor_thrusts_n(airframe)
    assert thrusts == pytest.approx((per_rotor_n,) * 4, rel=1e-9), thrusts
    area_m2 = math.pi * airframe.rotors[0].radius_m ** 2
    shaft_w = 4 * per_rotor_n ** 1.5 / math.sqrt(2 * SEA_LEVEL_DENSITY_KG_M3 * area_m2) / FIGURE_OF_MERIT
    assert RotorPower.from_airframe(airframe).hover_shaft_power_w() == pytest.approx(shaft_w, rel=1e-12)


def test_quad_x_hovers_like_an_iris():
    battery, params, airframe = _battery("quad_x")
    power_w = battery.hover_power_w(air_density_kg_m3(HOME_ALT_M))
    analytic_s = _analytic_endurance_s(battery, params, air_density_kg_m3(HOME_ALT_M))
    simulated_s = _simulated_endurance_s(battery, airframe, HOME_ALT_M)
    sea_level_w = battery.hover_power_w(SEA_LEVEL_DENSITY_KG_M3)
    print(f"\nquad_x hover: {power_w:.1f} W at {HOME_ALT_M:.0f} m ({sea_level_w:.1f} W at sea level); "
          f"to BAT_CRIT_THR {analytic_s / 60:.1f} min (energy / power), {simulated_s / 60:.1f} min (battery model)")
    assert QUAD_X_POWER_W[0] <= power_w <= QUAD_X_POWER_W[1], power_w
    assert QUAD_X_ENDURANCE_MIN[0] <= simulated_s / 60 <= QUAD_X_ENDURANCE_MIN[1], simulated_s / 60
    # the model loses a little more to the I R drop than the energy budget counts
    assert 0.97 <= simulated_s / analytic_s <= 1.0, (simulated_s, analytic_s)


@pytest.mark.parametrize("name", list_autopilot_airframes())
def test_every_airframe_hovers_for_minutes_not_seconds_or_hours(name):
    battery, params, airframe = _battery(name)
    simulated_s = _simulated_endurance_s(battery, airframe, HOME_ALT_M)
    print(f"\n{name}: {battery.hover_power_w(air_density_kg_m3(HOME_ALT_M)):.1f} W hover, "
          f"{params.get('BAT1_N_CELLS')}S {params.get('BAT1_CAPACITY'):.0f} mAh, {simulated_s / 60:.1f} min to critical")
    assert ANY_ENDURANCE_MIN[0] <= simulated_s / 60 <= ANY_ENDURANCE_MIN[1], simulated_s / 60
