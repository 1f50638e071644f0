"""The battery on the wire, decoded with pymavlink: BATTERY_STATUS as PX4 streams it (per-cell
voltages, current, consumed charge and energy, remaining, time remaining, charge state), SYS_STATUS's
battery fields and bits, and HEARTBEAT.system_status under a failsafe."""
from dataclasses import replace

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.checks import Check
from mavlink_fake_app import Bench, of_type

SECOND = 250                       # polls per sim second
HOVER_U = 0.7302                   # motor command of an iris rotor at 3.763 N (quad_x hover)


@pytest.fixture
def bench():
    b = Bench()
    yield b
    b.close()


def _drained(bench, consumed_mah: float, cells: int = 3):
    """The fake app's pack with `cells` cells, consumed_mah drawn, flying at the hover command."""
    params, battery = bench.app.params, bench.app.battery
    assert params.set("BAT1_N_CELLS", cells).ok
    battery.apply_params(params)
    battery.consumed_mah = consumed_mah
    battery.energy_consumed_j = consumed_mah * 3.6 * 11.5          # J at ~11.5 V
    battery.update(0, [HOVER_U] * 4 + [0.0] * 12, armed=True)
    return battery


def test_battery_status_carries_each_cell_and_the_pack_figures(bench):
    b = _drained(bench, 1234.4)
    msg = of_type(bench.step(2 * SECOND + 10), "BATTERY_STATUS")[-1]
    cell_mv = round(b.voltage_v / 3 * 1000)
    assert msg.id == 0 and msg.battery_function == mavlink.MAV_BATTERY_FUNCTION_ALL
    assert msg.type == mavlink.MAV_BATTERY_TYPE_LIPO and msg.temperature == 32767, msg   # INT16_MAX: unknown
    assert list(msg.voltages) == [cell_mv] * 3 + [65535] * 7, msg.voltages
    assert list(msg.voltages_ext) == [0, 0, 0, 0], msg.voltages_ext
    assert msg.current_battery == round(b.current_a * 100), (msg.current_battery, b.current_a)     # cA
    assert msg.current_consumed == 1234 and msg.energy_consumed == round(b.energy_consumed_j / 100)  # mAh, hJ
    assert msg.battery_remaining == round(100 * b.remaining) == 76, msg.battery_remaining
    assert msg.time_remaining == int(b.time_remaining_s) and msg.time_remaining > 0, msg.time_remaining
    assert msg.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_OK
    assert 15.0 < b.current_a < 18.0, b.current_a                 # ~190 W at ~11.6 V


def test_packs_beyond_ten_cells_continue_in_voltages_ext(bench):
    b = _drained(bench, 0.0, cells=12)
    msg = of_type(bench.step(2 * SECOND + 10), "BATTERY_STATUS")[-1]
    cell_mv = round(b.voltage_v / 12 * 1000)
    assert list(msg.voltages) == [cell_mv] * 10 and list(msg.voltages_ext) == [cell_mv, cell_mv, 0, 0], msg


def test_charge_state_follows_the_levels(bench):
    _drained(bench, 0.94 * bench.app.params.get("BAT1_CAPACITY"))
    msg = of_type(bench.step(2 * SECOND + 10), "BATTERY_STATUS")[-1]
    assert msg.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL and msg.battery_remaining == 6, msg


def test_sys_status_battery_fields_and_bits(bench):
    b = _drained(bench, 510.0)
    s = of_type(bench.step(SECOND), "SYS_STATUS")[-1]
    assert s.voltage_battery == round(b.voltage_v * 1000) and s.current_battery == round(b.current_a * 100)
    assert s.battery_remaining == 90, s.battery_remaining
    bit = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    assert s.onboard_control_sensors_present & bit and s.onboard_control_sensors_health & bit
    st = bench.app.commander.status
    bench.app.commander.status = replace(st, checks=st.checks + (Check("battery", False, "Low battery"),))
    s = of_type(bench.step(SECOND), "SYS_STATUS")[-1]
    assert s.onboard_control_sensors_present & bit and not s.onboard_control_sensors_health & bit


def test_no_battery_simulated_no_battery_reported(bench):
    assert bench.app.params.set("SIM_BAT_ENABLE", 0).ok
    bench.app.battery.apply_params(bench.app.params)
    msgs = bench.step(3 * SECOND)
    assert not of_type(msgs, "BATTERY_STATUS")
    s = of_type(msgs, "SYS_STATUS")[-1]
    assert (s.voltage_battery, s.current_battery, s.battery_remaining) == (65535, -1, -1), s
    assert not s.onboard_control_sensors_present & mavlink.MAV_SYS_STATUS_SENSOR_BATTERY


@pytest.mark.parametrize("armed, failsafe, warning, state", [
    (False, "Battery critical", 3, mavlink.MAV_STATE_STANDBY),
    (True, None, 2, mavlink.MAV_STATE_ACTIVE),                  # LOW only warns: no failsafe
    (True, "Battery critical", 3, mavlink.MAV_STATE_CRITICAL),
    (True, "GCS link lost", 1, mavlink.MAV_STATE_CRITICAL),     # PX4: any failsafe armed -> CRITICAL
    (True, "Battery emergency", 4, mavlink.MAV_STATE_EMERGENCY),
])
def test_heartbeat_system_status_under_a_failsafe(bench, armed, failsafe, warning, state):
    bench.app.commander.status = replace(bench.app.commander.status, armed=armed, failsafe=failsafe,
                                         battery_warning=warning)
    hb = of_type(bench.step(SECOND), "HEARTBEAT")[-1]
    assert hb.system_status == state, (hb.system_status, state)
