"""What a ground station sees on the wire: identity, mode encoding, stream contents and rates."""
import math

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.checks import Check
from autopilot.commander.px4_modes import MAIN_AUTO, MAIN_POSCTL, SUB_AUTO_LOITER
from autopilot.commander.status import MANUAL_SIGNAL_DISABLED, MANUAL_SIGNAL_MISSING, MANUAL_SIGNAL_PRESENT
from mavlink_fake_app import HOME_ALT_M, HOME_LAT_DEG, Bench, estimate, of_type
from dataclasses import replace


@pytest.fixture
def bench():
    b = Bench()
    yield b
    b.close()


def test_heartbeat_identity_and_px4_mode(bench):
    msgs = bench.step(250)                 # one sim second
    hbs = of_type(msgs, "HEARTBEAT")
    assert len(hbs) == 1, len(hbs)
    hb = hbs[0]
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4 and hb.type == mavlink.MAV_TYPE_QUADROTOR
    assert hb.custom_mode == (MAIN_AUTO << 16) | (SUB_AUTO_LOITER << 24), hex(hb.custom_mode)
    assert mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode) == "LOITER"
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink.MAV_STATE_STANDBY
    bench.app.commander.status = replace(bench.app.commander.status, armed=True, main_mode=MAIN_POSCTL, sub_mode=0)
    hb = of_type(bench.step(250), "HEARTBEAT")[0]
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and hb.system_status == mavlink.MAV_STATE_ACTIVE
    assert mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode) == "POSCTL"


def test_default_rates_over_ten_sim_seconds(bench):
    msgs = bench.step(2500)
    counts = {}
    for m in msgs:
        counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
    expected = {"HEARTBEAT": 10, "SYS_STATUS": 10, "EXTENDED_SYS_STATE": 10, "ATTITUDE": 150,
                "ATTITUDE_QUATERNION": 100, "LOCAL_POSITION_NED": 10, "GLOBAL_POSITION_INT": 50,
                "GPS_RAW_INT": 10, "HOME_POSITION": 5, "VFR_HUD": 40, "SYSTEM_TIME": 10,
                "BATTERY_STATUS": 5, "ALTITUDE": 10}
    for name, n in expected.items():
        assert abs(counts.get(name, 0) - n) <= 1, (name, counts.get(name), n)


def test_position_messages_carry_the_estimate_in_mavlink_units(bench):
    bench.app.core.estimate = estimate(pos_ned_m=(10.0, -5.0, -20.0), vel_ned_m_s=(1.5, -0.5, -2.0),
                                       yaw_rad=math.radians(270.0))
    msgs = bench.step(250)
    g = of_type(msgs, "GLOBAL_POSITION_INT")[-1]
    est = bench.app.core.estimate
    assert g.lat == round(est.lat_deg * 1e7) and g.lon == round(est.lon_deg * 1e7), (g.lat, g.lon)
    assert g.alt == round((HOME_ALT_M + 20.0) * 1000) and g.relative_alt == 20000, (g.alt, g.relative_alt)
    assert (g.vx, g.vy, g.vz) == (150, -50, -200) and g.hdg == 27000, g
    lp = of_type(msgs, "LOCAL_POSITION_NED")[-1]
    assert (lp.x, lp.y, lp.z) == pytest.approx((10.0, -5.0, -20.0)) and lp.vz == pytest.approx(-2.0)
    hud = of_type(msgs, "VFR_HUD")[-1]
    assert hud.heading == 270 and hud.climb == pytest.approx(2.0) and hud.alt == pytest.approx(HOME_ALT_M + 20)
    assert hud.groundspeed == pytest.approx(math.hypot(1.5, 0.5), rel=1e-6)
    att = of_type(msgs, "ATTITUDE")[-1]
    assert att.yaw == pytest.approx(math.radians(270.0) - 2 * math.pi) or att.yaw == pytest.approx(math.radians(270))
    q = of_type(msgs, "ATTITUDE_QUATERNION")[-1]
    assert (q.q1, q.q4) == pytest.approx((math.cos(math.radians(135)), math.sin(math.radians(135))), abs=1e-6)
    alt = of_type(msgs, "ALTITUDE")[-1]
    assert alt.altitude_relative == pytest.approx(20.0) and alt.altitude_amsl == pytest.approx(HOME_ALT_M + 20)


def test_gps_home_battery_system_time(bench):
    msgs = bench.step(2 * 250 + 10)
    gps = of_type(msgs, "GPS_RAW_INT")[-1]
    assert gps.fix_type == 3 and gps.satellites_visible == 10 and gps.lat == round(HOME_LAT_DEG * 1e7)
    assert gps.h_acc == 800 and gps.v_acc == 1200 and gps.eph == 65535, gps
    home = of_type(msgs, "HOME_POSITION")[-1]
    assert home.latitude == round(HOME_LAT_DEG * 1e7) and home.altitude == round(HOME_ALT_M * 1000)
    bat = of_type(msgs, "BATTERY_STATUS")[-1]
    cell_mv = round(bench.app.battery.voltage_v / 3 * 1000)      # 3S: three cells alike
    assert bat.voltages[:4] == [cell_mv] * 3 + [65535], bat.voltages
    assert bat.battery_remaining == 100 and bat.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_OK
    st = of_type(msgs, "SYSTEM_TIME")[-1]
    assert st.time_unix_usec == 1_700_000_000_000_000 and st.time_boot_ms > 0


def test_no_position_messages_without_a_valid_estimate_and_no_home_without_home(bench):
    bench.app.core.estimate = estimate(ok=False)
    bench.app.commander.status = replace(bench.app.commander.status, home=None)
    bench.app.gps = None
    msgs = bench.step(500)
    for name in ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "HOME_POSITION"):
        assert not of_type(msgs, name), name
    gps = of_type(msgs, "GPS_RAW_INT")
    assert gps and gps[-1].fix_type == mavlink.GPS_FIX_TYPE_NO_GPS


def test_sys_status_bits_follow_checks_and_prearm(bench):
    msgs = bench.step(250)
    s = of_type(msgs, "SYS_STATUS")[-1]
    prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK
    gyro = mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    gps = mavlink.MAV_SYS_STATUS_SENSOR_GPS
    assert s.onboard_control_sensors_present & prearm and s.onboard_control_sensors_health & prearm
    assert s.onboard_control_sensors_health & gyro and s.onboard_control_sensors_health & gps
    assert s.voltage_battery == round(bench.app.battery.voltage_v * 1000) and s.battery_remaining == 100
    st = bench.app.commander.status
    bench.app.commander.status = replace(st, checks=(Check("gyro", False, "no data"), Check("GPS fix", True, "")))
    s = of_type(bench.step(250), "SYS_STATUS")[-1]
    assert not s.onboard_control_sensors_health & prearm and not s.onboard_control_sensors_health & gyro
    assert s.onboard_control_sensors_health & gps


@pytest.mark.parametrize("manual_signal, bits", [
    (MANUAL_SIGNAL_PRESENT, (True, True, True)),      # PX4 SYS_STATUS.hpp: present, enabled, healthy
    (MANUAL_SIGNAL_MISSING, (False, True, False)),    # required but missing: enabled, not healthy
    (MANUAL_SIGNAL_DISABLED, (False, False, False)),  # COM_RC_IN_MODE 4: not required
])
def test_sys_status_rc_receiver_bits_follow_the_manual_control_signal(bench, manual_signal, bits):
    rc = mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    bench.app.commander.status = replace(bench.app.commander.status, manual_signal=manual_signal)
    s = of_type(bench.step(250), "SYS_STATUS")[-1]
    got = (bool(s.onboard_control_sensors_present & rc), bool(s.onboard_control_sensors_enabled & rc),
           bool(s.onboard_control_sensors_health & rc))
    assert got == bits, f"{manual_signal}: RC receiver (present, enabled, health) {got}"
    assert s.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO, "the other bits unchanged"


def test_extended_sys_state_landed_and_vtol_undefined(bench):
    e = of_type(bench.step(250), "EXTENDED_SYS_STATE")[-1]
    assert e.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
    assert e.vtol_state == mavlink.MAV_VTOL_STATE_UNDEFINED


def test_statustext_for_every_event_long_text_in_chunks(bench):
    bench.step(1)
    bench.app.events.emit(6, "Armed", "arming")
    long_text = "Arming denied: position estimate: not valid because the GPS has no 3D fix yet"
    bench.app.events.emit(2, long_text, "refusal")
    texts = of_type(bench.step(1), "STATUSTEXT")
    assert texts[0].text == "Armed" and texts[0].severity == 6 and texts[0].chunk_seq == 0
    chunks = texts[1:]
    assert len(chunks) == 2 and [c.chunk_seq for c in chunks] == [0, 1], chunks
    assert chunks[0].id == chunks[1].id != 0
    assert "".join(c.text for c in chunks) == long_text


def test_replies_also_go_to_a_peer_learned_from_its_traffic(bench):
    bench.step(1)
    bench.other.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    bench.step(1)
    msgs = bench.other.drain()
    bench.step(250)
    got = bench.other.drain()
    assert of_type(got, "HEARTBEAT") and of_type(bench.client.received, "HEARTBEAT"), (len(got), len(msgs))
    assert bench.app.commander.gcs_heartbeats, "a GCS heartbeat reaches the commander"


def test_sequence_numbers_increase_per_link(bench):
    msgs = bench.step(100)
    seqs = [m.get_seq() for m in msgs]
    assert all((b - a) % 256 == 1 for a, b in zip(seqs, seqs[1:])), seqs[:20]


def test_sensor_bit_map_names_real_commander_checks():
    from autopilot.commander.battery_failsafe import CHECK_NAME as BATTERY_CHECK
    from autopilot.commander.checks import preflight_checks
    from autopilot.mavlink.vehicle_messages import CHECK_SENSOR_BITS
    names = {c.name for c in preflight_checks(None, -1, -1, False)} | {BATTERY_CHECK}
    assert set(CHECK_SENSOR_BITS) <= names, set(CHECK_SENSOR_BITS) - names


def test_time_restart_restarts_streams(bench):
    bench.step(500)
    bench.app.t_us = 0                       # the simulator restarted
    hbs = of_type(bench.step(250), "HEARTBEAT")
    assert len(hbs) == 1, len(hbs)


def test_failure_reactions_on_the_wire_termination_descend_and_motor_health(bench):
    """HEARTBEAT during a termination (FLIGHT_TERMINATION, PX4's main mode MANUAL) and a Descend
    (CRITICAL, AUTO.LAND as PX4 encodes NAVIGATION_STATE_DESCEND); SYS_STATUS MOTOR_OUTPUTS
    unhealthy while a motor failed."""
    from autopilot.commander.px4_modes import MAIN_MANUAL, SUB_AUTO_LAND
    st = bench.app.commander.status
    bench.app.commander.status = replace(st, armed=True, main_mode=MAIN_AUTO, sub_mode=SUB_AUTO_LAND,
                                         mode_name="DESCEND", failsafe="Position lost", motor_failure_mask=0b10)
    msgs = bench.step(250)
    hb, s = of_type(msgs, "HEARTBEAT")[-1], of_type(msgs, "SYS_STATUS")[-1]
    assert hb.system_status == mavlink.MAV_STATE_CRITICAL
    assert hb.custom_mode == (MAIN_AUTO << 16) | (SUB_AUTO_LAND << 24), hex(hb.custom_mode)
    motors = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    assert s.onboard_control_sensors_present & motors and not s.onboard_control_sensors_health & motors
    bench.app.commander.status = replace(st, armed=True, main_mode=MAIN_MANUAL, sub_mode=0, mode_name="TERMINATION",
                                         failsafe="Flight termination", terminated=True)
    msgs = bench.step(250)
    hb, s = of_type(msgs, "HEARTBEAT")[-1], of_type(msgs, "SYS_STATUS")[-1]
    assert hb.system_status == mavlink.MAV_STATE_FLIGHT_TERMINATION and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.custom_mode == MAIN_MANUAL << 16, hex(hb.custom_mode)
    assert s.onboard_control_sensors_health & motors
