"""The autopilot's direct HIL framing (autopilot/hil/frames.py) against pymavlink: layouts, decoded
values of random messages (MAVLink 2 trailing-zero truncation included), byte-identical
HIL_ACTUATOR_CONTROLS, and rejection of anything it must leave to pymavlink."""
from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.hil import frames as hf
from contract import mavlink_framing as v2

RNG = np.random.default_rng(7)


def _f32(x: float) -> float:
    return float(np.float32(x))


def test_layouts_and_crc_extras_are_pymavlink_s():
    for cls, wire in ((mavlink.MAVLink_hil_sensor_message, v2.HIL_SENSOR_WIRE),
                      (mavlink.MAVLink_hil_gps_message, v2.HIL_GPS_WIRE),
                      (mavlink.MAVLink_hil_state_quaternion_message, v2.HIL_STATE_WIRE),
                      (mavlink.MAVLink_hil_actuator_controls_message, v2.HIL_ACTUATOR_WIRE)):
        assert wire.size == cls.unpacker.size, (cls.msgname, wire.format, cls.unpacker.format)
        assert v2.CRC_EXTRA[cls.id] == cls.crc_extra, cls.msgname


def _sensor(mav, t_us, **zero):
    v = dict(xacc=RNG.normal(0, 3), yacc=RNG.normal(0, 3), zacc=-9.8 + RNG.normal(0, 1),
             xgyro=RNG.normal(0, 1), ygyro=RNG.normal(0, 1), zgyro=RNG.normal(0, 1), xmag=0.21, ymag=-0.02,
             zmag=0.42, abs_pressure=955.3, diff_pressure=0.0, pressure_alt=488.2, temperature=15.5,
             fields_updated=0x1FFF, id=0)
    v.update(zero)
    return mav.hil_sensor_encode(t_us, **v).pack(mav), v


@pytest.mark.parametrize("trailing_zeros", [False, True])
def test_hil_sensor_decodes_as_pymavlink_does(trailing_zeros):
    mav = mavlink.MAVLink(None, 1, 200)
    frame = hf.SensorFrame()
    for k in range(50):
        zero = dict(fields_updated=0, id=0, temperature=0.0) if trailing_zeros else {}
        data, v = _sensor(mav, 4000 * (k + 1), **zero)
        ref = mavlink.MAVLink(None).parse_char(data)
        assert hf.decode_hil_sensor(data, frame), data.hex()
        assert frame.time_usec == ref.time_usec == 4000 * (k + 1)
        assert list(frame.accel_frd) == [ref.xacc, ref.yacc, ref.zacc]
        assert list(frame.gyro_frd) == [ref.xgyro, ref.ygyro, ref.zgyro]
        assert list(frame.mag_frd) == [ref.xmag, ref.ymag, ref.zmag]
        assert (frame.abs_pressure_hpa, frame.temperature_c, frame.fields_updated, frame.sensor_id) == \
            (ref.abs_pressure, ref.temperature, ref.fields_updated, ref.id)
    if trailing_zeros:
        assert len(data) < v2.HEADER_LEN + v2.HIL_SENSOR_WIRE.size + 2, "pymavlink should have trimmed the payload"


def test_hil_gps_and_state_decode_as_pymavlink_does():
    mav = mavlink.MAVLink(None, 1, 200)
    gps = mav.hil_gps_encode(123456, 3, 473977420, 85455940, 488123, 50, 80, 350, -120, 340, 12, 9000, 12,
                             0, 0).pack(mav)
    ref = mavlink.MAVLink(None).parse_char(gps)
    got = hf.decode_hil_gps(gps)
    for name in ("time_usec", "fix_type", "lat", "lon", "alt", "eph", "epv", "vel", "vn", "ve", "vd", "cog",
                 "satellites_visible", "id", "yaw"):
        assert getattr(got, name) == getattr(ref, name), name
    q = [0.9, 0.1, -0.3, math.sqrt(1 - 0.81 - 0.01 - 0.09)]
    state = mav.hil_state_quaternion_encode(99, q, 0.1, -0.2, 0.3, 473977420, 85455940, 488000, 120, -30, 5,
                                            0, 0, 10, -20, -1000).pack(mav)
    ref = mavlink.MAVLink(None).parse_char(state)
    got = hf.decode_hil_state_quaternion(state)
    assert list(got.attitude_quaternion) == list(ref.attitude_quaternion)
    for name in ("time_usec", "rollspeed", "pitchspeed", "yawspeed", "lat", "lon", "alt", "vx", "vy", "vz",
                 "ind_airspeed", "true_airspeed", "xacc", "yacc", "zacc"):
        assert getattr(got, name) == getattr(ref, name), name


def test_corrupt_truncated_signed_or_other_frames_are_left_to_pymavlink():
    mav = mavlink.MAVLink(None, 1, 200)
    frame = hf.SensorFrame()
    data, _ = _sensor(mav, 4000)
    bad_crc = bytearray(data)
    bad_crc[-1] ^= 0xFF
    flipped = bytearray(data)
    flipped[20] ^= 0x01
    signed = bytearray(data)
    signed[2] = 0x01
    two = data + data
    v1 = bytearray(data)
    v1[0] = 0xFE                                 # a MAVLink 1 marker
    for bad in (bytes(bad_crc), bytes(flipped), bytes(signed), two, data[:-3], b"", b"\xfd", data[:9], bytes(v1)):
        assert not hf.decode_hil_sensor(bad, frame), bad.hex()
    assert frame.time_usec == 0, "a refused frame must leave the reused frame untouched"
    hb = mav.heartbeat_encode(2, 12, 0, 0, 0).pack(mav)
    assert not hf.decode_hil_sensor(hb, frame) and hf.decode_hil_gps(hb) is None
    assert hf.decode_hil_state_quaternion(data) is None, "a HIL_SENSOR is not a HIL_STATE_QUATERNION"


@pytest.mark.parametrize("controls", [
    [0.51, 0.49, 0.52, 0.48] + [0.0] * 12,      # a quad: 12 trailing zero floats trimmed
    [0.0] * 16,                                  # disarmed
    list(RNG.uniform(-1.0, 1.0, 16)),            # every channel used
])
def test_actuator_frames_are_byte_identical_to_pymavlink(controls):
    seq_source = mavlink.MAVLink(None, 3, 1)
    packer = hf.ActuatorPacker(seq_source, 3, 1)
    ref_mav = mavlink.MAVLink(None, 3, 1)
    for k, (mode, flags) in enumerate(((129, 1), (1, 1), (0, 0))):
        ref_mav.seq = seq_source.seq
        want = ref_mav.hil_actuator_controls_encode(4000 * k, [_f32(c) for c in controls], mode, flags).pack(ref_mav)
        got = bytes(packer.pack(4000 * k, np.array(controls), mode, flags))
        assert got == want, f"\n{got.hex()}\n{want.hex()}"
        assert seq_source.seq == (k + 1) % 256, "every frame takes the link's next sequence number"
        decoded = mavlink.MAVLink(None).parse_char(got)
        assert decoded.time_usec == 4000 * k and decoded.mode == mode and decoded.flags == flags
