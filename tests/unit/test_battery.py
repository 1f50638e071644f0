"""Battery model: charge integration, linear open-circuit voltage, I R drop, motor power law."""
import math

import pytest

from autopilot.battery import (
    CHARGE_STATE_CRITICAL, CHARGE_STATE_LOW, CHARGE_STATE_OK, PARAMS, Battery, motor_max_power_w,
)
from autopilot.params.store import ParamStore

CH = (0, 1, 2, 3)


def make(**overrides):
    params = ParamStore(PARAMS, overrides=overrides)
    return params, Battery(params, CH, (100.0,) * 4)


def test_full_pack_open_circuit_voltage_at_rest():
    params, b = make()
    b.update(0, [0.0] * 16, armed=False)
    e = 3 * params.get("BAT1_V_CHARGED")            # float32-stored 4.05 V per cell
    # avionics 3 W only: I = P / V, V = E - I R
    r = 3 * params.get("BAT1_R_INTERNAL")
    v = 0.5 * (e + math.sqrt(e * e - 4 * 3.0 * r))
    assert b.voltage_v == pytest.approx(v, abs=1e-6) and b.current_a == pytest.approx(3.0 / v, rel=1e-6)


def test_current_follows_cube_of_motor_command_over_efficiency():
    params, b = make(BAT1_R_INTERNAL=0.0, SIM_BAT_P_AVION=0.0)
    b.update(0, [0.5] * 4 + [0.0] * 12, armed=True)
    p_w = 4 * 100.0 * 0.5 ** 3 / params.get("SIM_BAT_EFF")
    assert b.current_a == pytest.approx(p_w / (3 * params.get("BAT1_V_CHARGED")), rel=1e-12), b.current_a
    b.update(1, [0.5] * 4 + [0.0] * 12, armed=False)      # disarmed: motors draw nothing
    assert b.current_a == 0.0


def test_discharge_integrates_in_sim_time_and_voltage_falls_linearly():
    params, b = make(BAT1_R_INTERNAL=0.0, SIM_BAT_P_AVION=0.0, BAT1_CAPACITY=1000.0)
    controls = [0.6] * 4 + [0.0] * 12
    t = 0
    b.update(t, controls, armed=True)
    i0 = b.current_a
    for _ in range(250 * 60):        # one sim minute at 250 Hz
        t += 4000
        b.update(t, controls, armed=True)
    # constant power: current rises as voltage falls; consumed lies between I0*t and I_end*t
    lo, hi = i0 * 60 / 3.6, b.current_a * 60 / 3.6
    assert lo <= b.consumed_mah <= hi, (lo, b.consumed_mah, hi)
    soc = 1.0 - b.consumed_mah / 1000.0
    assert b.remaining == pytest.approx(soc)
    v_empty, v_full = params.get("BAT1_V_EMPTY"), params.get("BAT1_V_CHARGED")
    assert b.voltage_v == pytest.approx(3 * (v_empty + (v_full - v_empty) * soc), rel=1e-12)
    assert b.energy_consumed_j > 0


def test_time_going_backwards_adds_no_charge():
    _, b = make()
    b.update(10_000_000, [1.0] * 16, armed=True)
    before = b.consumed_mah
    b.update(0, [1.0] * 16, armed=True)
    assert b.consumed_mah == before


def test_charge_states_follow_thresholds():
    _, b = make(BAT1_CAPACITY=100.0)
    assert b.charge_state == CHARGE_STATE_OK
    b.consumed_mah = 86.0
    assert b.charge_state == CHARGE_STATE_LOW
    b.consumed_mah = 94.0
    assert b.charge_state == CHARGE_STATE_CRITICAL


def test_overload_is_capped_at_the_max_power_point():
    params, b = make(BAT1_R_INTERNAL=0.2)
    b.update(0, [1.0] * 4 + [0.0] * 12, armed=True)      # 533 W asked of a pack that gives at most 61 W
    e = 3 * params.get("BAT1_V_CHARGED")
    r = 3 * params.get("BAT1_R_INTERNAL")
    assert b.voltage_v == pytest.approx(0.5 * e) and b.current_a == pytest.approx(e / (2 * r)), (b.voltage_v, b.current_a)


def test_nan_and_out_of_range_commands_are_safe():
    _, b = make()
    b.update(0, [math.nan, -1.0, 5.0, 0.0] + [0.0] * 12, armed=True)
    assert math.isfinite(b.current_a) and math.isfinite(b.voltage_v)


def test_bad_construction_is_refused():
    params = ParamStore(PARAMS)
    with pytest.raises(ValueError, match="channel"):
        Battery(params, (0, 16), (1.0, 1.0))
    with pytest.raises(ValueError, match="motor powers"):
        Battery(params, (0, 1), (1.0,))


def test_motor_power_from_drag_constant():
    # PX4 Gazebo iris: motor constant 8.55e-6, moment constant 0.016 -> km = 1.368e-7, w_max 1100 rad/s
    assert motor_max_power_w(1.368e-7, 1100.0) == pytest.approx(182.1, rel=1e-3)
