"""Battery model: momentum-theory load, charge integration in sim time, linear open-circuit voltage,
I R drop, PX4's warning levels and time remaining, the SIM_BAT_* parameters, bad input."""
import math

import pytest

from autopilot.battery import (
    BATTERY_PERIOD_US, CHARGE_STATE_CRITICAL, CHARGE_STATE_EMERGENCY, CHARGE_STATE_LOW, CHARGE_STATE_OK, PARAMS,
    Battery,
)
from autopilot.params.store import ParamStore
from autopilot.rotor_power import FIGURE_OF_MERIT, SEA_LEVEL_DENSITY_KG_M3, RotorPower

CH = (0, 1, 2, 3)
KF_N_S2, W_MAX_RAD_S, RADIUS_M = 5.84e-6, 1100.0, 0.127      # the iris rotor of quad_x.toml
T_MAX_N = KF_N_S2 * W_MAX_RAD_S ** 2
HOVER_N = 3.763                                               # quad_x: 1.535 kg x g / 4
STEP_US = 4000                                                # one HIL_SENSOR period


def make(**overrides):
    params = ParamStore(PARAMS, overrides=overrides)
    rotors = RotorPower.from_rotors(CH, (T_MAX_N,) * 4, (RADIUS_M,) * 4, (HOVER_N,) * 4)
    return params, Battery(params, rotors)


def controls(u: float) -> list[float]:
    return [u] * 4 + [0.0] * 12


def hover_u() -> float:
    return math.sqrt(HOVER_N / KF_N_S2) / W_MAX_RAD_S        # w = u w_max, T = kF w^2


def run(b: Battery, seconds: float, u: float, t_us: int = 0, armed: bool = True) -> int:
    for _ in range(int(seconds * 1e6 / STEP_US)):
        b.maybe_update(t_us, controls(u), armed)
        t_us += STEP_US
    return t_us


def test_full_pack_open_circuit_voltage_at_rest():
    params, b = make()
    b.update(0, [0.0] * 16, armed=False)
    e = 3 * params.get("BAT1_V_CHARGED")            # float32-stored 4.05 V per cell
    r = 3 * params.get("BAT1_R_INTERNAL")
    v = 0.5 * (e + math.sqrt(e * e - 4 * 3.0 * r))  # avionics 3 W only: I = P / V, V = E - I R
    assert b.voltage_v == pytest.approx(v, abs=1e-6) and b.current_a == pytest.approx(3.0 / v, rel=1e-6)
    assert b.cell_voltage_v == pytest.approx(v / 3, rel=1e-12) and b.connected


def test_load_is_momentum_theory_power_over_figure_of_merit_and_efficiency():
    params, b = make(BAT1_R_INTERNAL=0.0, SIM_BAT_P_AVION=0.0)
    u = 0.6
    b.update(0, controls(u), armed=True)
    thrust_n = KF_N_S2 * (u * W_MAX_RAD_S) ** 2
    ideal_w = thrust_n ** 1.5 / math.sqrt(2 * SEA_LEVEL_DENSITY_KG_M3 * math.pi * RADIUS_M ** 2)
    expected_w = 4 * ideal_w / FIGURE_OF_MERIT / params.get("SIM_BAT_EFF")
    assert b.voltage_v * b.current_a == pytest.approx(expected_w, rel=1e-9), (b.voltage_v * b.current_a, expected_w)
    b.update(1, controls(u), armed=False)          # disarmed: motors draw nothing
    assert b.current_a == 0.0


def test_thinner_air_takes_more_power():
    _, b = make(BAT1_R_INTERNAL=0.0, SIM_BAT_P_AVION=0.0)
    b.update(0, controls(0.7), armed=True)
    sea_level_w = b.voltage_v * b.current_a
    b.update(1, controls(0.7), armed=True, alt_amsl_m=1000.0)
    high_w = b.voltage_v * b.current_a
    ratio = high_w / sea_level_w
    # ISA: 1.2250 kg/m^3 at sea level, 1.1117 at 1000 m (ICAO Doc 7488); P ~ rho^-1/2
    assert ratio == pytest.approx(math.sqrt(1.2250 / 1.1117), rel=2e-4), ratio


def test_discharge_integrates_in_sim_time_and_voltage_falls_linearly():
    params, b = make(BAT1_R_INTERNAL=0.0, SIM_BAT_P_AVION=0.0, BAT1_CAPACITY=1000.0)
    b.update(0, controls(0.6), armed=True)
    i0 = b.current_a
    run(b, 60.0, 0.6, t_us=BATTERY_PERIOD_US)
    # constant power: current rises as voltage falls; consumed lies between I0*t and I_end*t
    lo, hi = i0 * 60 / 3.6, b.current_a * 60 / 3.6
    assert 0.99 * lo <= b.consumed_mah <= hi, (lo, b.consumed_mah, hi)
    soc = 1.0 - b.consumed_mah / 1000.0
    assert b.remaining == pytest.approx(soc)
    v_empty, v_full = params.get("BAT1_V_EMPTY"), params.get("BAT1_V_CHARGED")
    assert b.voltage_v == pytest.approx(3 * (v_empty + (v_full - v_empty) * soc), rel=1e-12)
    assert b.energy_consumed_j == pytest.approx(b.voltage_v * b.current_a * 60, rel=0.02), b.energy_consumed_j


def test_updates_run_at_50_hz_of_sim_time():
    _, b = make()
    ran = sum(b.maybe_update(t, controls(0.5), True) for t in range(0, 1_000_000, STEP_US))
    assert ran == 1_000_000 // BATTERY_PERIOD_US, ran


def test_time_going_backwards_adds_no_charge():
    _, b = make()
    b.update(10_000_000, [1.0] * 16, armed=True)
    before = b.consumed_mah
    b.update(0, [1.0] * 16, armed=True)
    assert b.consumed_mah == before


@pytest.mark.parametrize("consumed_mah, state", [
    (84.9, CHARGE_STATE_OK),           # remaining 0.151, above BAT_LOW_THR 0.15 (PX4 compares with <)
    (85.1, CHARGE_STATE_LOW),
    (93.1, CHARGE_STATE_CRITICAL),     # below BAT_CRIT_THR 0.07
    (95.1, CHARGE_STATE_EMERGENCY),    # below BAT_EMERGEN_THR 0.05
])
def test_charge_states_follow_px4_thresholds(consumed_mah, state):
    _, b = make(BAT1_CAPACITY=100.0)
    b.consumed_mah = consumed_mah
    assert b.charge_state == state, (b.remaining, b.charge_state)


def test_overload_is_capped_at_the_max_power_point():
    params, b = make(BAT1_R_INTERNAL=0.2)
    b.update(0, controls(1.0), armed=True)         # ~330 W asked of a pack that gives at most 61 W
    e = 3 * params.get("BAT1_V_CHARGED")
    r = 3 * params.get("BAT1_R_INTERNAL")
    assert b.voltage_v == pytest.approx(0.5 * e) and b.current_a == pytest.approx(e / (2 * r)), (b.voltage_v, b.current_a)


def test_nan_and_out_of_range_commands():
    _, b = make()
    avionics_w = b.load_power_w([0.0] * 16, armed=True)
    assert b.load_power_w([math.nan] * 4 + [0.0] * 12, armed=True) == avionics_w      # NaN draws nothing
    assert b.load_power_w([-1.0] * 4 + [0.0] * 12, armed=True) == avionics_w
    assert b.load_power_w(controls(5.0), armed=True) == b.load_power_w(controls(1.0), armed=True)
    b.update(0, [math.nan, -1.0, 5.0, 0.0] + [0.0] * 12, armed=True)
    assert math.isfinite(b.current_a) and math.isfinite(b.voltage_v)


@pytest.mark.parametrize("args, problem", [
    (((0, 16), (T_MAX_N,) * 2, (RADIUS_M,) * 2, (HOVER_N,) * 2), "channel"),
    (((0, 1), (T_MAX_N,), (RADIUS_M,) * 2, (HOVER_N,) * 2), "one of each"),
    (((0,), (T_MAX_N,), (0.0,), (HOVER_N,)), "radius"),
    (((0,), (math.nan,), (RADIUS_M,), (HOVER_N,)), "thrust"),
    (((0,), (T_MAX_N,), (RADIUS_M,), (-1.0,)), "hover thrust"),
])
def test_bad_rotor_figures_are_refused(args, problem):
    with pytest.raises(ValueError, match=problem):
        RotorPower.from_rotors(*args)
    with pytest.raises(TypeError, match="RotorPower"):
        Battery(ParamStore(PARAMS), None)


def test_sim_bat_drain_empties_a_full_pack_in_that_time_of_hover():
    _, b = make(SIM_BAT_DRAIN=60.0)
    t = run(b, 30.0, hover_u())
    half = b.remaining
    run(b, 30.0, hover_u(), t_us=t)
    print(f"\nSIM_BAT_DRAIN 60 s: {100 * half:.1f} % left after 30 s of hover, {100 * b.remaining:.1f} % after 60 s")
    # the drain scale uses the mean open-circuit voltage; the I R drop costs a little more current
    assert 0.45 <= half <= 0.52 and b.remaining <= 0.04, (half, b.remaining)
    assert b.drain_scale > 10.0, b.drain_scale      # the physical pack lasts ~18 min


def test_sim_bat_min_pct_is_a_floor_and_raising_it_refills():
    params, b = make(SIM_BAT_DRAIN=60.0, SIM_BAT_MIN_PCT=40.0)
    t = run(b, 90.0, hover_u())
    assert b.remaining == pytest.approx(0.40, abs=1e-6), b.remaining
    energy = b.energy_consumed_j
    run(b, 5.0, hover_u(), t_us=t)
    assert b.remaining == pytest.approx(0.40, abs=1e-6) and b.energy_consumed_j == energy
    assert params.set("SIM_BAT_MIN_PCT", 100.0).ok
    b.apply_params(params)                           # the app routes SIM_BAT* changes (wiring.py)
    assert b.remaining == 1.0 and b.charge_state == CHARGE_STATE_OK


def test_an_injected_battery_failure_reads_empty_until_cleared():
    """MAV_CMD_INJECT_FAILURE battery OFF (PX4 battery_simulator: 'battery empty'): the pack reads
    empty at the empty cell voltage, the emergency level; cleared, the real charge is back."""
    params, b = make()
    t = run(b, 10.0, hover_u())
    charge = b.remaining
    b.forced_empty = True
    t = run(b, 1.0, 0.0, t_us=t, armed=False)
    assert b.remaining == 0.0 and b.charge_state == CHARGE_STATE_EMERGENCY, (b.remaining, b.charge_state)
    empty_v = 3 * params.get("BAT1_V_EMPTY")
    assert b.voltage_v <= empty_v + 1e-6, f"{b.voltage_v:.3f} V while forced empty, empty pack {empty_v:.3f} V"
    b.forced_empty = False
    run(b, 1.0, 0.0, t_us=t, armed=False)
    assert b.remaining == pytest.approx(charge, abs=1e-3), (b.remaining, charge)


def test_sim_bat_enable_0_drains_nothing():
    _, b = make(SIM_BAT_ENABLE=0)
    run(b, 10.0, 0.8)
    assert not b.connected and b.consumed_mah == 0.0 and b.remaining == 1.0


def test_time_remaining_from_the_average_current():
    params, b = make(SIM_BAT_P_AVION=0.0)
    capacity_as = params.get("BAT1_CAPACITY") * 3.6
    b.update(0, controls(0.0), armed=False)
    assert b.time_remaining_s == pytest.approx(capacity_as / params.get("BAT_AVRG_CURRENT"), rel=1e-6)
    run(b, 300.0, hover_u())                         # six time constants of the 50 s average
    expected_s = b.remaining * capacity_as / b.current_a
    print(f"\ntime remaining after 5 min of hover: {b.time_remaining_s:.0f} s (charge / current: {expected_s:.0f} s)")
    assert b.time_remaining_s == pytest.approx(expected_s, rel=0.01), (b.time_remaining_s, expected_s)


@pytest.mark.parametrize("name, value", [
    ("BAT1_CAPACITY", math.nan), ("BAT1_CAPACITY", 0.0), ("BAT1_N_CELLS", 0), ("BAT1_N_CELLS", 2.5),
    ("BAT_CRIT_THR", 0.5), ("SIM_BAT_DRAIN", -1.0), ("SIM_BAT_DRAIN", math.inf), ("SIM_BAT_MIN_PCT", 101.0),
    ("SIM_BAT_EFF", 0.0), ("SIM_BAT_ENABLE", 2), ("BAT_AVRG_CURRENT", -5.0),
])
def test_bad_battery_parameters_are_refused_and_change_nothing(name, value):
    params, b = make()
    before = params.get(name)
    result = params.set(name, value)
    assert not result.ok and params.get(name) == before, result
    b.apply_params(params)
    b.update(0, controls(0.5), armed=True)
    assert math.isfinite(b.voltage_v) and math.isfinite(b.current_a) and b.remaining == 1.0
