"""HIL message conversions (MAVLink units -> SI) and the --hil address parser."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.hil.link import HilAddressError, parse_hil_address
from autopilot.hil.messages import (
    HilPacker, deg_from_deg_e7, gps_fix_from_hil_gps, ground_truth_from_hil_state, m_from_cm_accuracy,
    m_s2_from_milli_g,
)


def _roundtrip(buf: bytes):
    parser = mavlink.MAVLink(None)
    msgs = parser.parse_buffer(buf)
    assert msgs is not None and len(msgs) == 1, msgs
    return msgs[0]


def test_hil_gps_to_si():
    mav = mavlink.MAVLink(None, 1, 1)
    buf = mav.hil_gps_encode(123, 3, 473977420, 85455940, 488123, 80, 120, 500, 300, -400, 150,
                             65535, 12).pack(mav)
    fix = gps_fix_from_hil_gps(_roundtrip(buf), 4000)
    assert fix.fix_type == 3 and fix.time_us == 4000
    assert abs(fix.lat_deg - 47.397742) < 1e-9 and abs(fix.lon_deg - 8.545594) < 1e-9, fix
    assert fix.alt_m == pytest.approx(488.123) and fix.eph_m == pytest.approx(0.8)
    assert fix.epv_m == pytest.approx(1.2) and fix.satellites == 12
    assert fix.vel_ned_m_s == pytest.approx((3.0, -4.0, 1.5)), fix.vel_ned_m_s


def test_unknown_sentinels():
    assert math.isnan(m_from_cm_accuracy(65535)) and deg_from_deg_e7(-1800000000) == -180.0
    assert m_s2_from_milli_g(1000) == pytest.approx(9.80665)
    mav = mavlink.MAVLink(None, 1, 1)
    buf = mav.hil_gps_encode(0, 0, 0, 0, 0, 65535, 65535, 65535, 0, 0, 0, 65535, 255).pack(mav)
    fix = gps_fix_from_hil_gps(_roundtrip(buf), 0)
    assert math.isnan(fix.eph_m) and math.isnan(fix.epv_m) and fix.satellites == -1, fix


def test_hil_state_quaternion_to_si():
    mav = mavlink.MAVLink(None, 1, 1)
    buf = mav.hil_state_quaternion_encode(8000, [0.7071068, 0.0, 0.0, 0.7071068], 0.1, -0.2, 0.3,
                                          473977420, 85455940, 498000, 100, -200, 50, 0, 0, 0, 0, -1000).pack(mav)
    truth = ground_truth_from_hil_state(_roundtrip(buf))
    assert truth.time_usec == 8000 and truth.alt_m == pytest.approx(498.0)
    assert truth.vel_ned_m_s == pytest.approx((1.0, -2.0, 0.5))
    assert truth.accel_frd_m_s2 == pytest.approx((0.0, 0.0, -9.80665))
    assert truth.omega_frd_rad_s == pytest.approx((0.1, -0.2, 0.3))


def test_actuator_controls_flags_and_mode_as_px4():
    packer = HilPacker(1, 1, mavlink.MAV_TYPE_QUADROTOR)
    controls = [0.5, 0.6, 0.7, 0.8] + [0.0] * 12
    msg = _roundtrip(packer.actuator_controls(123456, controls, armed=True))
    assert msg.get_type() == "HIL_ACTUATOR_CONTROLS" and msg.time_usec == 123456
    assert msg.flags & 1 == 1, "lockstep flag (bit 0) must be set"
    assert msg.mode == 129, f"mode {msg.mode}: custom mode enabled (1) | safety armed (128)"
    assert list(msg.controls[:4]) == pytest.approx([0.5, 0.6, 0.7, 0.8])
    assert _roundtrip(packer.actuator_controls(1, controls, armed=False)).mode == 1
    hb = _roundtrip(packer.heartbeat(armed=False))
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4 and hb.base_mode & 128 == 0
    cmd = _roundtrip(packer.set_message_interval(115, 4000))
    assert (cmd.command, cmd.param1, cmd.param2) == (mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 115.0, 4000.0)


@pytest.mark.parametrize("text", ["udp:127.0.0.1", "http:127.0.0.1:4560", "udp:127.0.0.1:0",
                                  "tcp:127.0.0.1:70000", "udp:localhost:4560", "udp::4560", "tcp:1.2.3.4:x"])
def test_bad_hil_addresses_are_refused_with_a_reason(text):
    with pytest.raises(HilAddressError) as info:
        parse_hil_address(text)
    assert text in str(info.value) or "port" in str(info.value), str(info.value)


def test_good_hil_addresses():
    a = parse_hil_address("tcp:127.0.0.1:4561")
    assert (a.kind, a.host, a.port, str(a)) == ("tcp", "127.0.0.1", 4561, "tcp:127.0.0.1:4561")
