"""HIL message packing: unit conversions at the protocol edge and wire round trips."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from sitl.dynamics.vehicle import Truth
from contract.hil_timing import SENSOR_PERIOD_US
from sitl.hil_messages import (
    SIM_COMPONENT_ID,
    SIM_SYSTEM_ID,
    UINT16_UNKNOWN,
    HilPacker,
    deg_to_degE7,
    m_s2_to_mg_i16,
    m_s_to_cm_s_i16,
    m_s_to_cm_s_u16,
    m_to_cm_u16,
    m_to_mm,
    rad_to_cdeg_heading_u16,
)
from sitl.sensors import GpsSample, HilSensorSample


def parse_one(data: bytes):
    parser = mavlink.MAVLink(None)
    msgs = parser.parse_buffer(data)
    assert msgs is not None and len(msgs) == 1, f"expected one frame, parsed {msgs}"
    return msgs[0]


def test_conversions_scale_round_and_saturate():
    assert deg_to_degE7(47.397742) == 473977420
    assert deg_to_degE7(-180.0) == -1800000000
    assert m_to_mm(488.0) == 488000 and m_to_mm(-0.0004) == 0 and m_to_mm(0.0006) == 1
    assert m_to_cm_u16(1.234) == 123
    assert m_to_cm_u16(1e6) == UINT16_UNKNOWN - 1, "a huge accuracy saturates below 'unknown'"
    assert m_to_cm_u16(-1.0) == 0
    assert m_s_to_cm_s_i16(-1.005) == -100 and m_s_to_cm_s_i16(-1.006) == -101
    assert m_s_to_cm_s_i16(400.0) == 32767 and m_s_to_cm_s_i16(-400.0) == -32768
    assert m_s_to_cm_s_u16(12.34) == 1234
    assert rad_to_cdeg_heading_u16(math.pi / 2) == 9000
    assert rad_to_cdeg_heading_u16(-math.pi / 2) == 27000, "headings wrap into [0, 36000)"
    assert rad_to_cdeg_heading_u16(2 * math.pi - 1e-9) == 0
    assert m_s2_to_mg_i16(-9.80665) == -1000
    assert m_s2_to_mg_i16(1e6) == 32767


def test_conversions_never_raise_on_non_finite_input():
    nan, inf = math.nan, math.inf
    assert deg_to_degE7(nan) == 0 and m_to_mm(inf) == 0
    assert m_to_cm_u16(nan) == UINT16_UNKNOWN and m_s_to_cm_s_u16(inf) == UINT16_UNKNOWN
    assert m_s_to_cm_s_i16(-inf) == 0 and m_s2_to_mg_i16(nan) == 0
    assert rad_to_cdeg_heading_u16(nan) == UINT16_UNKNOWN


def sensor_sample(t_us: int, flags: int) -> HilSensorSample:
    return HilSensorSample(t_us, 0.1, -0.2, -9.81, 0.01, -0.02, 0.03, 0.21, 0.015, 0.43,
                           955.25, 0.0, 488.5, 15.0, flags)


def test_hil_sensor_round_trip_identity_and_sequence():
    packer = HilPacker()
    first = parse_one(packer.pack_hil_sensor(sensor_sample(4000, 7167)))
    second = parse_one(packer.pack_hil_sensor(sensor_sample(8000, 7167 | (1 << 31))))
    assert first.get_type() == "HIL_SENSOR"
    assert (first.get_srcSystem(), first.get_srcComponent()) == (SIM_SYSTEM_ID, SIM_COMPONENT_ID) == (1, 200)
    assert second.get_seq() == (first.get_seq() + 1) % 256, "each frame takes the next sequence number"
    assert first.time_usec == 4000 and second.time_usec == 4000 + SENSOR_PERIOD_US
    assert first.fields_updated == 7167 and second.fields_updated == 7167 | (1 << 31)
    for name, value in (("xacc", 0.1), ("zacc", -9.81), ("zgyro", 0.03), ("xmag", 0.21),
                        ("abs_pressure", 955.25), ("pressure_alt", 488.5), ("temperature", 15.0)):
        assert getattr(first, name) == pytest.approx(value, rel=1e-6), name
    assert first.id == 0


def test_hil_gps_units():
    gps = GpsSample(time_usec=100_000, lat_deg=47.3977421, lon_deg=8.5455939, alt_m=488.123,
                    vel_ned_m_s=np.array([3.0, 4.0, -0.5]), ground_speed_m_s=5.0,
                    cog_rad=math.atan2(4.0, 3.0), eph_m=0.8, epv_m=1.2, fix_type=3,
                    satellites_visible=10, measurement_time_usec=0)
    msg = parse_one(HilPacker().pack_hil_gps(gps))
    assert msg.get_type() == "HIL_GPS"
    assert (msg.lat, msg.lon, msg.alt) == (473977421, 85455939, 488123)
    assert (msg.eph, msg.epv) == (80, 120), "accuracies in cm"
    assert (msg.vel, msg.vn, msg.ve, msg.vd) == (500, 300, 400, -50), "velocities in cm/s"
    assert msg.cog == round(math.degrees(math.atan2(4.0, 3.0)) * 100), "course in cdeg"
    assert (msg.fix_type, msg.satellites_visible, msg.time_usec) == (3, 10, 100_000)


def test_hil_gps_course_unknown_when_standing_still():
    gps = GpsSample(0, 47.0, 8.0, 400.0, np.zeros(3), 0.0, 0.0, 1.0, 1.0, 3, 10, 0)
    assert parse_one(HilPacker().pack_hil_gps(gps)).cog == UINT16_UNKNOWN


def test_hil_state_quaternion_units():
    half = math.sqrt(0.5)
    truth = Truth(pos_ned_m=np.array([1.0, 2.0, -3.0]), vel_ned_m_s=np.array([0.5, -0.25, -1.0]),
                  q_ned_frd=np.array([half, 0.0, 0.0, half]),
                  omega_frd_rad_s=np.array([0.1, -0.2, 0.3]),
                  specific_force_frd_m_s2=np.array([0.0, 0.0, -9.80665]),
                  rotor_w_rad_s=np.zeros(4), servo_angle_rad=np.zeros(0), on_ground=False,
                  mean_specific_force_frd_m_s2=np.array([0.0, 0.0, -9.80665]),
                  mean_omega_frd_rad_s=np.array([0.1, -0.2, 0.3]))
    msg = parse_one(HilPacker().pack_hil_state_quaternion(8000, truth, 47.5, 8.5, 491.0, 1.0, 1.1))
    assert msg.get_type() == "HIL_STATE_QUATERNION"
    assert msg.attitude_quaternion == pytest.approx([half, 0.0, 0.0, half], rel=1e-6)
    assert (msg.rollspeed, msg.pitchspeed, msg.yawspeed) == pytest.approx((0.1, -0.2, 0.3), rel=1e-6)
    assert (msg.lat, msg.lon, msg.alt) == (475000000, 85000000, 491000)
    assert (msg.vx, msg.vy, msg.vz) == (50, -25, -100), "NED velocity in cm/s"
    assert (msg.ind_airspeed, msg.true_airspeed) == (100, 110)
    assert (msg.xacc, msg.yacc, msg.zacc) == (0, 0, -1000), "specific force in milli-g"


def test_command_ack_targets_the_sender():
    msg = parse_one(HilPacker().pack_command_ack(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                                                 mavlink.MAV_RESULT_ACCEPTED, 1, 1))
    assert (msg.command, msg.result, msg.target_system, msg.target_component) == (511, 0, 1, 1)


class _PeerTransport:
    """Stands in for a UDP transport whose peer is ("127.0.0.1", 1)."""
    is_stream = False
    peer = ("127.0.0.1", 1)
    on_closed = None

    def describe(self, source):
        return str(source)

    def send(self, data):
        return True


def actuator_frame(controls, mode, flags, t_us=123_456_789) -> bytes:
    return mavlink.MAVLink_hil_actuator_controls_message(t_us, controls, mode, flags).pack(
        mavlink.MAVLink(None, 1, 1))


@pytest.mark.parametrize("controls, mode, flags", [
    ([0.5] * 16, 128, 1),                         # full 81-byte payload
    ([0.25, 0.5, 0.75, 1.0] + [0.0] * 12, 0, 0),   # trailing zeros trimmed from the wire
    ([0.0] * 16, 0, 0),                           # everything trimmed but time_usec
])
def test_actuator_fast_decode_equals_pymavlink(controls, mode, flags):
    from sitl.hil_link import HilLink, LinkCounters

    link = HilLink(_PeerTransport(), LinkCounters(), HilPacker())
    frame = actuator_frame(controls, mode, flags)
    link._on_chunk(frame, _PeerTransport.peer)
    reference = mavlink.MAVLink(None).parse_char(frame)
    assert link.actuator_count == 1
    assert list(link.controls) == list(np.float32(reference.controls)), (link.controls, reference.controls)
    assert (link.actuator_mode, link.actuator_flags, link.actuator_time_usec) == \
        (reference.mode, reference.flags, reference.time_usec)


def test_actuator_frame_with_bad_crc_or_from_a_stranger_is_not_applied():
    from sitl.hil_link import HilLink, LinkCounters

    counters = LinkCounters()
    link = HilLink(_PeerTransport(), counters, HilPacker())
    frame = actuator_frame([1.0] * 16, 128, 1)
    link._on_chunk(frame[:-1] + bytes([frame[-1] ^ 1]), _PeerTransport.peer)
    link._on_chunk(frame, ("127.0.0.1", 2))
    assert link.actuator_count == 0 and not link.controls.any(), link.controls
    assert (counters.bad_frame, counters.foreign_peer) == (1, 1), counters.as_dict()


def pymavlink_frame(msg, seq: int) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=SIM_SYSTEM_ID, srcComponent=SIM_COMPONENT_ID)
    mav.seq = seq
    return msg.pack(mav)


@pytest.mark.parametrize("scale", [0.0, 1.0, -3.7, 1e-3])  # 0: an all-zero tail is trimmed
def test_frames_are_byte_for_byte_pymavlinks(scale):
    """HilPacker writes its frames itself; they must be exactly pymavlink's, trimming and CRC
    included, for values that leave zero bytes at the payload's end and ones that do not."""
    rng = np.random.default_rng(int(abs(scale) * 1000) + 1)
    packer = HilPacker()
    values = (scale * rng.standard_normal(13)).tolist()
    fields = 7167 if scale else 0
    sample = HilSensorSample(123456, *values, fields)
    ours = packer.pack_hil_sensor(sample)
    theirs = pymavlink_frame(mavlink.MAVLink_hil_sensor_message(123456, *values, fields, 0), 0)
    assert ours == theirs, f"HIL_SENSOR\n ours   {ours.hex()}\n theirs {theirs.hex()}"

    lat, lon, alt = 47.0 + scale, 8.0 - scale, 400.0 * scale
    vel = np.array([scale, -2.0 * scale, 0.5 * scale])
    speed = float(np.hypot(vel[0], vel[1]))
    gps = GpsSample(time_usec=200_000, lat_deg=lat, lon_deg=lon, alt_m=alt, vel_ned_m_s=vel,
                    ground_speed_m_s=speed, cog_rad=float(np.arctan2(vel[1], vel[0]) % (2 * np.pi)),
                    eph_m=0.9, epv_m=1.78, fix_type=3, satellites_visible=10,
                    measurement_time_usec=80_000)
    ours = packer.pack_hil_gps(gps)
    theirs = pymavlink_frame(mavlink.MAVLink_hil_gps_message(
        200_000, 3, deg_to_degE7(lat), deg_to_degE7(lon), m_to_mm(alt), 90, 178,
        m_s_to_cm_s_u16(speed), m_s_to_cm_s_i16(vel[0]), m_s_to_cm_s_i16(vel[1]),
        m_s_to_cm_s_i16(vel[2]),
        rad_to_cdeg_heading_u16(gps.cog_rad) if speed > 0 else UINT16_UNKNOWN, 10, 0, 0), 1)
    assert ours == theirs, f"HIL_GPS\n ours   {ours.hex()}\n theirs {theirs.hex()}"

    q = np.array([1.0, 0.1 * scale, -0.2 * scale, 0.05 * scale])
    q /= np.linalg.norm(q)
    omega, force = scale * rng.standard_normal(3), scale * rng.standard_normal(3)
    truth = Truth(pos_ned_m=np.zeros(3), vel_ned_m_s=vel, q_ned_frd=q, omega_frd_rad_s=omega,
                  specific_force_frd_m_s2=force, rotor_w_rad_s=np.zeros(4),
                  servo_angle_rad=np.zeros(0), on_ground=False,
                  mean_specific_force_frd_m_s2=force, mean_omega_frd_rad_s=omega)
    ours = packer.pack_hil_state_quaternion(8000, truth, lat, lon, alt, 2.0 * scale, 2.1 * scale)
    theirs = pymavlink_frame(mavlink.MAVLink_hil_state_quaternion_message(
        8000, q.tolist(), *omega.tolist(), deg_to_degE7(lat), deg_to_degE7(lon), m_to_mm(alt),
        *(m_s_to_cm_s_i16(v) for v in vel), m_s_to_cm_s_u16(2.0 * scale),
        m_s_to_cm_s_u16(2.1 * scale), *(m_s2_to_mg_i16(f) for f in force)), 2)
    assert ours == theirs, f"HIL_STATE_QUATERNION\n ours   {ours.hex()}\n theirs {theirs.hex()}"


def test_frames_without_the_fastcrc_binding(monkeypatch):
    """The pure-Python CRC fallback gives the same frame."""
    import contract.mavlink_framing as mavlink_framing

    sample = sensor_sample(4000, 7167)
    fast = HilPacker().pack_hil_sensor(sample)
    monkeypatch.setattr(mavlink_framing, "_mcrf4xx", None)
    assert HilPacker().pack_hil_sensor(sample) == fast
