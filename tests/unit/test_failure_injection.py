"""MAV_CMD_INJECT_FAILURE: PX4's answers (DENIED while SYS_FAILURE_EN is 0, UNSUPPORTED outside what
PX4's handlers accept), and the failures applied to the sensor data and the motor outputs."""
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as M

from autopilot.faults.injection import (ACCEPTED, DENIED, UNSUPPORTED, FailureInjection)
from autopilot.faults.sensor_path import HIL_SENSOR_UPDATED_ABS_PRESSURE, HIL_SENSOR_UPDATED_MAG, SensorFaults
from autopilot.hil.messages import GpsFix
from mavlink_fake_app import Bench, of_type

ALL_FIELDS = 0x1FFF
FIX = GpsFix(1000, 3, 47.397742, 8.545594, 488.0, (1.0, 2.0, 0.5), 0.8, 1.2, 10)


def test_disabled_injection_is_denied_with_the_reason():
    inj = FailureInjection(4)
    out = inj.request(False, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0)
    assert out.result == DENIED and "SYS_FAILURE_EN" in out.text, out
    assert not inj.any_active


@pytest.mark.parametrize("unit, kind, instance, result, words", [
    (M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_GARBAGE, 0, UNSUPPORTED, "gyro garbage not supported"),
    (M.FAILURE_UNIT_SENSOR_OPTICAL_FLOW, M.FAILURE_TYPE_OFF, 0, UNSUPPORTED, "optical flow off"),
    (M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 5, UNSUPPORTED, "motor instance 5"),     # a quad
    (M.FAILURE_UNIT_SYSTEM_BATTERY, M.FAILURE_TYPE_OFF, 1, UNSUPPORTED, "battery instance 1"),
    (M.FAILURE_UNIT_SENSOR_ACCEL, M.FAILURE_TYPE_OFF, 2, UNSUPPORTED, "accel instance 2"),   # one IMU
    (77, M.FAILURE_TYPE_OFF, 0, UNSUPPORTED, "unit 77"),
    (M.FAILURE_UNIT_SENSOR_GPS, 99, 0, UNSUPPORTED, "type 99"),
])
def test_what_px4_does_not_support_is_refused_and_nothing_changes(unit, kind, instance, result, words):
    inj = FailureInjection(4)
    out = inj.request(True, unit, kind, instance)
    assert out.result == result and words in out.text, out
    assert not inj.any_active and inj.revision == 0


def test_motors_by_instance_one_based_and_zero_for_all_then_ok_clears():
    inj = FailureInjection(6)
    assert inj.request(True, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 2).result == ACCEPTED
    assert inj.stopped_motors() == (1,)
    assert inj.request(True, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 0).result == ACCEPTED
    assert inj.stopped_motors() == (0, 1, 2, 3, 4, 5)
    assert inj.request(True, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OK, 3).result == ACCEPTED
    assert inj.stopped_motors() == (0, 1, 3, 4, 5)
    out = inj.request(True, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OK, 0)
    assert out.result == ACCEPTED and out.text == "Failure cleared: motor ok" and not inj.any_active, out
    assert inj.stopped_motors() == ()


def test_imu_mag_and_baro_off_and_stuck():
    inj = FailureInjection(4)
    path = SensorFaults(inj)
    accel, gyro, mag = np.array([0.1, 0.2, -9.8]), np.array([0.01, 0.02, 0.03]), np.array([0.2, 0.0, 0.4])
    inj.request(True, M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_STUCK, 0)
    inj.request(True, M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_OFF, 1)
    inj.request(True, M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_STUCK, 0)
    path.sample(accel, gyro, mag, 955.0, ALL_FIELDS)
    path.sample(accel + 1.0, gyro + 1.0, mag + 1.0, 950.0, ALL_FIELDS)   # the sensors move on
    assert np.array_equal(path.accel_frd_m_s2, accel + 1.0), path.accel_frd_m_s2
    assert np.array_equal(path.gyro_frd_rad_s, gyro), f"stuck gyro {path.gyro_frd_rad_s}, want the first {gyro}"
    assert path.abs_pressure_hpa[0] == 955.0 and path.fields_updated & HIL_SENSOR_UPDATED_ABS_PRESSURE
    assert path.fields_updated & HIL_SENSOR_UPDATED_MAG == 0, hex(path.fields_updated)
    inj.request(True, M.FAILURE_UNIT_SENSOR_ACCEL, M.FAILURE_TYPE_OFF, 0)
    path.sample(accel, gyro, mag, 955.0, ALL_FIELDS)
    assert np.all(np.isnan(path.accel_frd_m_s2)), "accel off: the IMU sample must read as missing"
    inj.request(True, M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_OK, 0)
    inj.request(True, M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_STUCK, 0)   # a new episode holds a new value
    path.sample(accel, gyro + 2.0, mag, 955.0, ALL_FIELDS)
    assert np.array_equal(path.gyro_frd_rad_s, gyro + 2.0), path.gyro_frd_rad_s


def test_gps_off_stuck_and_wrong_as_px4():
    inj = FailureInjection(4)
    path = SensorFaults(inj)
    inj.request(True, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_WRONG, 0)
    wrong = path.fix(FIX)
    assert (wrong.lat_deg - FIX.lat_deg, wrong.lon_deg - FIX.lon_deg, wrong.alt_m - FIX.alt_m) == (1.0, 1.0, 100.0)
    assert np.allclose(np.subtract(wrong.vel_ned_m_s, FIX.vel_ned_m_s), (5.0, -8.0, 2.0)), wrong.vel_ned_m_s
    inj.request(True, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_STUCK, 0)
    first = path.fix(FIX)
    later = path.fix(GpsFix(2000, 3, 47.4, 8.6, 500.0, (0.0, 0.0, 0.0), 0.8, 1.2, 10))
    assert later.time_us == 2000 and (later.lat_deg, later.alt_m) == (first.lat_deg, first.alt_m) == (FIX.lat_deg, 488.0)
    inj.request(True, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0)
    assert path.fix(FIX) is None
    inj.request(True, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OK, 0)
    assert path.fix(FIX) == FIX


def _inject(bench, *params):
    msgs = bench.exchange(lambda mav: mav.command_long_send(1, 1, M.MAV_CMD_INJECT_FAILURE, 0, *params, 0, 0, 0, 0))
    acks = [a for a in of_type(msgs, "COMMAND_ACK") if a.command == M.MAV_CMD_INJECT_FAILURE]
    assert len(acks) == 1, msgs
    return acks[0].result, [t.text for t in of_type(msgs, "STATUSTEXT")]


def test_over_mavlink_denied_until_sys_failure_en_then_a_signal_failure_drops_the_ground_links():
    bench = Bench()
    try:
        bench.step(1)
        bench.client.drain()
        result, texts = _inject(bench, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0)
        assert result == M.MAV_RESULT_DENIED and any("SYS_FAILURE_EN" in t for t in texts), texts
        assert bench.app.params.set("SYS_FAILURE_EN", 1).ok
        result, texts = _inject(bench, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0)
        assert result == M.MAV_RESULT_ACCEPTED and "Failure injected: GPS off" in texts, texts
        result, texts = _inject(bench, M.FAILURE_UNIT_SENSOR_VIO, M.FAILURE_TYPE_OFF, 0)
        assert result == M.MAV_RESULT_UNSUPPORTED and "Failure VIO off not supported" in texts, texts
        for params in ((math.nan, M.FAILURE_TYPE_OFF, 0), (4.4, M.FAILURE_TYPE_OFF, 0),
                       (M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, -1), (M.FAILURE_UNIT_SENSOR_GPS, math.inf, 0)):
            result, texts = _inject(bench, *params)        # malformed: refused before the injection sees it
            assert result == M.MAV_RESULT_DENIED and any("whole numbers" in t for t in texts), (params, texts)
        assert bench.app.faults.revision == 1, "a malformed request changed what is injected"
        result, _ = _inject(bench, M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OFF, 0)
        assert result == M.MAV_RESULT_ACCEPTED
        before = bench.iface.stats()["ignored"].get("mavlink_signal_failure", 0)
        msgs = bench.exchange(lambda mav: mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                                1, 0, 0, 0, 0, 0, 0))
        assert not of_type(msgs, "COMMAND_ACK"), "a command got through a MAVLink signal failure"
        assert bench.iface.stats()["ignored"]["mavlink_signal_failure"] == before + 1, bench.iface.stats()["ignored"]
        result, _ = _inject(bench, M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OK, 0)
        assert result == M.MAV_RESULT_ACCEPTED and not bench.app.faults.kind(M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL)
        assert bench.iface.stats()["handler_errors"] == 0
    finally:
        bench.close()
