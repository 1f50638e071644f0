"""POSITION_TARGET_LOCAL_NED, ATTITUDE_TARGET and SERVO_OUTPUT_RAW: masks, scaling, round trip
through pymavlink's packer and parser."""
import math

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink import setpoint_messages as sm


def _round_trip(msg):
    enc = mavlink.MAVLink(None, 1, 1)
    return mavlink.MAVLink(None).parse_buffer(msg.pack(enc))[0]


def test_position_target_marks_velocity_controlled_axes_ignored():
    enc = mavlink.MAVLink(None, 1, 1)
    got = _round_trip(sm.position_target_local_ned(enc, 12_345_000, (math.nan, math.nan, -10.0),
                                                   (1.5, -0.5, 0.0), math.nan))
    mask = got.type_mask
    assert mask & mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE and mask & mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    assert not mask & mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE, f"z is position-controlled: mask {mask:#x}"
    assert not mask & mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE, f"vx is a setpoint: mask {mask:#x}"
    assert mask & mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE, f"NaN yaw must be ignored: mask {mask:#x}"
    assert got.time_boot_ms == 12_345 and got.coordinate_frame == mavlink.MAV_FRAME_LOCAL_NED
    assert abs(got.z + 10.0) < 1e-6 and abs(got.vx - 1.5) < 1e-6 and abs(got.vy + 0.5) < 1e-6, got


def test_attitude_target_carries_quaternion_rates_and_thrust():
    enc = mavlink.MAVLink(None, 1, 1)
    half = math.radians(10.0) / 2
    q = (math.cos(half), math.sin(half), 0.0, 0.0)       # 10 deg roll
    got = _round_trip(sm.attitude_target(enc, 4_000, q, (0.1, -0.2, 0.3), 0.55))
    assert max(abs(a - b) for a, b in zip(got.q, q)) < 1e-6, (got.q, q)
    assert abs(got.body_roll_rate - 0.1) < 1e-6 and abs(got.body_yaw_rate - 0.3) < 1e-6, got
    assert abs(got.thrust - 0.55) < 1e-6, got.thrust


def test_servo_output_raw_pwm_scaling():
    enc = mavlink.MAVLink(None, 1, 1)
    controls = [0.0, 0.5, 1.0, 1.7, -0.5] + [0.0] * 11
    kinds = {0: "motor", 1: "motor", 2: "motor", 3: "motor", 4: "servo"}
    got = _round_trip(sm.servo_output_raw(enc, 1_000_000, controls, kinds))
    raw = [getattr(got, f"servo{i}_raw") for i in range(1, 7)]
    assert raw == [1000, 1500, 2000, 2000, 1250, 0], f"PWM {raw}: motor 0..1 -> 1000..2000 us (clamped), " \
                                                      "servo -1..1 -> 1000..2000 us, unused 0"
    assert sm.pwm_us("motor", math.nan) == 0
