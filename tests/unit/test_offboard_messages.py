"""SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT and SET_ATTITUDE_TARGET decoded as PX4 v1.14's
receiver reads them (autopilot/mavlink/offboard_messages.py): masks, frames, rotations, thrust,
and what is refused (PX4's refusals, and this stack's own for infinities and broken quaternions).
Each message goes through pymavlink's packer and parser first, as it arrives on a link."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.offboard_signal import ACCELERATION, ATTITUDE, BODY_RATE, POSITION, VELOCITY
from autopilot.estimator.local_frame import LocalOrigin
from autopilot.events import CRITICAL, WARNING
from autopilot.mavlink import offboard_messages as om
from contract.mavlink_framing import HEADER_LEN, pack_frame
from offboard_masks import ACC_ONLY, POS_ONLY, VEL_BODY_YAWRATE, VEL_ONLY

M = mavlink
NAN = math.nan
ORIGIN = LocalOrigin(47.397742, 8.545594, 488.0)       # PX4 SITL default home
ALL_IGNORED = 0xFFFF                                               # every bit, the undefined high ones too


def _decoded(msg):
    enc = M.MAVLink(None, 255, 190)
    return M.MAVLink(None, 0, 0).decode(bytearray(msg.pack(enc)))


def local(mask, frame=M.MAV_FRAME_LOCAL_NED, x=1.0, y=2.0, z=-3.0, vx=0.5, vy=-0.5, vz=0.2, a=(0.1, 0.2, 0.3),
          yaw=0.7, yaw_rate=0.1):
    enc = M.MAVLink(None, 255, 190)
    return _decoded(enc.set_position_target_local_ned_encode(0, 1, 1, frame, mask, x, y, z, vx, vy, vz, *a, yaw,
                                                             yaw_rate))


def global_int(mask, frame=M.MAV_FRAME_GLOBAL_INT, north_m=10.0, east_m=-5.0, alt=498.0, v=(0.0, 0.0, 0.0),
               yaw=0.0):
    lat, lon, _ = ORIGIN.to_geodetic((north_m, east_m, 0.0))
    enc = M.MAVLink(None, 255, 190)
    return _decoded(enc.set_position_target_global_int_encode(0, 1, 1, frame, mask, round(lat * 1e7),
                                                              round(lon * 1e7), alt, *v, 0.0, 0.0, 0.0, yaw, 0.0))


def attitude(mask, q=(1.0, 0.0, 0.0, 0.0), rates=(0.1, -0.2, 0.3), thrust=0.6):
    enc = M.MAVLink(None, 255, 190)
    return _decoded(enc.set_attitude_target_encode(0, 1, 1, mask, list(q), *rates, thrust))


def attitude_with_thrust_body(mask, thrust_body, thrust=0.0):
    """A MAVLink 2 SET_ATTITUDE_TARGET with its thrust_body extension (pymavlink 2.4.50 cannot pack it)."""
    base = M.MAVLink_set_attitude_target_message(0, 1, 1, mask, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, thrust)
    packed = base.pack(M.MAVLink(None, 255, 190))
    payload = packed[HEADER_LEN:HEADER_LEN + packed[1]].ljust(om.SET_ATTITUDE_TARGET_BASE_LEN, b"\0")
    frame = pack_frame(0, 255, 190, base.id, payload + struct.pack("<3f", *thrust_body), bytes((base.crc_extra,)))
    return M.MAVLink(None, 0, 0).decode(bytearray(frame))


def q_yaw(yaw_rad):
    return (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))


# ---------------------------------------------------------------- LOCAL_NED
def test_position_only_setpoint_as_mavsdk_sends_it():
    sp = om.from_local_ned(local(POS_ONLY), 0.0, q_yaw(0.0))
    assert sp.pos_ned_m == pytest.approx((1.0, 2.0, -3.0)) and sp.yaw_rad == pytest.approx(0.7), sp
    assert all(math.isnan(v) for v in sp.vel_ned_m_s + sp.acc_ned_m_s2) and math.isnan(sp.yawspeed_rad_s), sp
    assert sp.kind == POSITION and sp.controls == (POSITION,)


def test_the_square_scripts_own_mask_is_position_only():
    from gcs_scripts.offboard_square import POSITION_ONLY     # gcs_scripts may not import autopilot: its own copy
    assert POSITION_ONLY == POS_ONLY, (bin(POSITION_ONLY), bin(POS_ONLY))


def test_every_field_set_when_the_mask_is_zero():
    sp = om.from_local_ned(local(0), 0.0, q_yaw(0.0))
    assert sp.controls == (POSITION, VELOCITY, ACCELERATION), sp
    assert sp.acc_ned_m_s2 == pytest.approx((0.1, 0.2, 0.3)) and sp.yawspeed_rad_s == pytest.approx(0.1), sp


def test_each_ignore_bit_ignores_its_own_axis_in_local_ned():
    mask = M.POSITION_TARGET_TYPEMASK_Y_IGNORE | M.POSITION_TARGET_TYPEMASK_VZ_IGNORE | M.POSITION_TARGET_TYPEMASK_AX_IGNORE
    sp = om.from_local_ned(local(mask), 0.0, q_yaw(0.0))
    assert math.isnan(sp.pos_ned_m[1]) and sp.pos_ned_m[0] == pytest.approx(1.0), sp.pos_ned_m
    assert math.isnan(sp.vel_ned_m_s[2]) and math.isnan(sp.acc_ned_m_s2[0]), sp


def test_velocity_and_acceleration_only_setpoints():
    sp = om.from_local_ned(local(VEL_ONLY), 0.0, q_yaw(0.0))
    assert sp.kind == VELOCITY and sp.vel_ned_m_s == pytest.approx((0.5, -0.5, 0.2)), sp
    sp = om.from_local_ned(local(ACC_ONLY), 0.0, q_yaw(0.0))
    assert sp.kind == ACCELERATION and math.isnan(sp.yaw_rad), sp


def test_an_unmasked_nan_stays_not_set():
    sp = om.from_local_ned(local(POS_ONLY, z=NAN), 0.0, q_yaw(0.0))
    assert math.isnan(sp.pos_ned_m[2]) and sp.kind == POSITION, sp


def test_body_ned_velocity_turns_with_the_yaw_and_acceleration_with_the_attitude():
    yaw = math.radians(90.0)
    sp = om.from_local_ned(local(VEL_BODY_YAWRATE, frame=M.MAV_FRAME_BODY_NED, vx=2.0, vy=0.0, vz=-0.5), yaw, q_yaw(yaw))
    assert sp.vel_ned_m_s == pytest.approx((0.0, 2.0, -0.5), abs=1e-6), "forward at yaw 90 deg is east"
    assert sp.yawspeed_rad_s == pytest.approx(0.1) and math.isnan(sp.yaw_rad) and all(math.isnan(p) for p in sp.pos_ned_m)
    pitch_up = (math.cos(math.radians(10) / 2), 0.0, math.sin(math.radians(10) / 2), 0.0)
    acc = om.from_local_ned(local(ACC_ONLY, frame=M.MAV_FRAME_BODY_NED, a=(1.0, 0.0, 0.0)), 0.0, pitch_up)
    expected = (math.cos(math.radians(10)), 0.0, -math.sin(math.radians(10)))
    assert acc.acc_ned_m_s2 == pytest.approx(expected, abs=1e-6), "body x of a nose-up vehicle points up"


def test_body_ned_one_ignored_component_ignores_the_vector_as_px4():
    mask = VEL_BODY_YAWRATE | M.POSITION_TARGET_TYPEMASK_VZ_IGNORE       # vx, vy set, vz ignored
    sp = om.from_local_ned(local(mask, frame=M.MAV_FRAME_BODY_NED), 0.0, q_yaw(0.0))
    assert isinstance(sp, om.Rejected) and sp.text == "SET_POSITION_TARGET_LOCAL_NED invalid", sp


def test_body_ned_position_is_not_supported_by_px4():
    sp = om.from_local_ned(local(POS_ONLY, frame=M.MAV_FRAME_BODY_NED), 0.0, q_yaw(0.0))
    assert isinstance(sp, om.Rejected) and sp.category == "invalid" and sp.statustext == CRITICAL, sp


@pytest.mark.parametrize("frame", [M.MAV_FRAME_LOCAL_OFFSET_NED, M.MAV_FRAME_BODY_OFFSET_NED, M.MAV_FRAME_GLOBAL,
                                   M.MAV_FRAME_LOCAL_ENU, 200])
def test_other_local_frames_are_unsupported_as_px4(frame):
    sp = om.from_local_ned(local(POS_ONLY, frame=frame), 0.0, q_yaw(0.0))
    assert isinstance(sp, om.Rejected), sp
    assert sp.text == f"SET_POSITION_TARGET_LOCAL_NED coordinate frame {frame} unsupported" and sp.statustext == CRITICAL


def test_force_and_empty_setpoints_are_refused_with_px4s_text():
    force = om.from_local_ned(local(ACC_ONLY | M.POSITION_TARGET_TYPEMASK_FORCE_SET), 0.0, q_yaw(0.0))
    assert isinstance(force, om.Rejected) and force.text == "SET_POSITION_TARGET_LOCAL_NED force not supported"
    for mask in (ALL_IGNORED, 0x0FFF, ALL_IGNORED & ~M.POSITION_TARGET_TYPEMASK_YAW_IGNORE):   # yaw alone is nothing
        empty = om.from_local_ned(local(mask), 0.0, q_yaw(0.0))
        assert isinstance(empty, om.Rejected) and empty.category == "invalid", (mask, empty)
    # the force bit without an acceleration is harmless (PX4 checks it only with one)
    sp = om.from_local_ned(local(POS_ONLY | M.POSITION_TARGET_TYPEMASK_FORCE_SET), 0.0, q_yaw(0.0))
    assert sp.kind == POSITION, sp


@pytest.mark.parametrize("field", ["x", "vy", "yaw", "yaw_rate"])
def test_an_infinity_in_a_used_field_is_refused(field):
    sp = om.from_local_ned(local(0, **{field: math.inf}), 0.0, q_yaw(0.0))
    assert isinstance(sp, om.Rejected) and sp.category == "non_finite" and sp.statustext == WARNING, sp


def test_an_infinity_in_an_ignored_field_is_harmless_and_body_rotation_does_not_hide_one():
    sp = om.from_local_ned(local(POS_ONLY, vx=math.inf), 0.0, q_yaw(0.0))
    assert sp.kind == POSITION, sp
    body = om.from_local_ned(local(VEL_BODY_YAWRATE, frame=M.MAV_FRAME_BODY_NED, vx=math.inf, vy=math.inf),
                             math.radians(45), q_yaw(math.radians(45)))     # cos inf - sin inf would be NaN
    assert isinstance(body, om.Rejected) and body.category == "non_finite", body


# ---------------------------------------------------------------- GLOBAL_INT
def test_global_position_projects_into_the_local_frame():
    sp = om.from_global_int(global_int(POS_ONLY, alt=498.0), ORIGIN, 490.0)
    assert sp.pos_ned_m == pytest.approx((10.0, -5.0, -10.0), abs=0.01), sp   # AMSL 498 m, origin 488 m


def test_relative_altitude_is_above_home():
    sp = om.from_global_int(global_int(POS_ONLY, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, alt=5.0), ORIGIN, 490.0)
    assert sp.pos_ned_m[2] == pytest.approx(-(490.0 + 5.0 - 488.0), abs=1e-6), sp.pos_ned_m


@pytest.mark.parametrize("frame, home_alt, category", [
    (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, NAN, "no_home"),
    (M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, 490.0, "no_terrain"),
])
def test_global_frames_px4_drops_silently(frame, home_alt, category):
    sp = om.from_global_int(global_int(POS_ONLY, frame=frame), ORIGIN, home_alt)
    assert isinstance(sp, om.Rejected) and sp.category == category and sp.statustext is None, sp


def test_global_position_without_a_global_estimate_is_dropped_silently():
    sp = om.from_global_int(global_int(POS_ONLY), None, NAN)
    assert isinstance(sp, om.Rejected) and sp.category == "no_global_position" and sp.statustext is None, sp


@pytest.mark.parametrize("frame", [M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_LOCAL_NED, 77])
def test_other_global_frames_are_invalid_as_px4(frame):
    sp = om.from_global_int(global_int(POS_ONLY, frame=frame), ORIGIN, 490.0)
    assert isinstance(sp, om.Rejected) and sp.text == f"SET_POSITION_TARGET_GLOBAL_INT invalid coordinate frame {frame}"


def test_global_velocity_needs_no_position_or_frame():
    sp = om.from_global_int(global_int(VEL_ONLY, frame=77, v=(1.0, 2.0, 0.0)), None, NAN)
    assert sp.kind == VELOCITY and sp.vel_ned_m_s == pytest.approx((1.0, 2.0, 0.0)), sp


def test_global_position_needs_all_three_axes_else_none():
    sp = om.from_global_int(global_int(POS_ONLY | M.POSITION_TARGET_TYPEMASK_Z_IGNORE), ORIGIN, 490.0)
    assert isinstance(sp, om.Rejected) and sp.category == "nothing_set" and sp.statustext is None, sp


def test_global_out_of_range_latitude_and_infinite_altitude_are_refused():
    enc = M.MAVLink(None, 255, 190)
    bad_lat = _decoded(enc.set_position_target_global_int_encode(0, 1, 1, M.MAV_FRAME_GLOBAL_INT, POS_ONLY,
                                                                 950_000_000, 0, 500.0, 0, 0, 0, 0, 0, 0, 0, 0))
    assert om.from_global_int(bad_lat, ORIGIN, 490.0).category == "location"
    assert om.from_global_int(global_int(POS_ONLY, alt=math.inf), ORIGIN, 490.0).category == "non_finite"


# ---------------------------------------------------------------- SET_ATTITUDE_TARGET
ALL_RATES_IGNORED = 0b0000_0111


def test_attitude_with_thrust_as_mavsdk_sends_it():
    q = q_yaw(0.3)
    sp = om.from_attitude_target(attitude(ALL_RATES_IGNORED, q=q, thrust=0.55))
    assert sp.kind == ATTITUDE and sp.q_ned_frd == pytest.approx(q) and sp.thrust == pytest.approx(0.55), sp
    assert math.isnan(sp.yawspeed_rad_s), "body yaw rate ignored: no yaw-rate feed-forward"


def test_attitude_with_a_body_yaw_rate_has_it_as_feed_forward_and_wins_over_rates():
    sp = om.from_attitude_target(attitude(0, q=q_yaw(0.3)))
    assert sp.kind == ATTITUDE and sp.yawspeed_rad_s == pytest.approx(0.3), sp


def test_body_rates_with_thrust_as_mavsdk_sends_them():
    sp = om.from_attitude_target(attitude(M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE, thrust=0.4))
    assert sp.kind == BODY_RATE and sp.rate_frd_rad_s == pytest.approx((0.1, -0.2, 0.3)), sp
    yaw_ignored = om.from_attitude_target(attitude(M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
                                                   | M.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE))
    assert yaw_ignored.rate_frd_rad_s[2] == 0.0, yaw_ignored


def test_thrust_ignored_is_zero_and_thrust_body_gives_its_minus_z():
    sp = om.from_attitude_target(attitude(ALL_RATES_IGNORED | M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE, thrust=0.7))
    assert sp.thrust == 0.0, "PX4's zero-initialised thrust when the throttle is ignored"
    msg = attitude_with_thrust_body(ALL_RATES_IGNORED | om.ATTITUDE_TARGET_TYPEMASK_THRUST_BODY_SET, (0.1, 0.0, -0.45))
    assert om.thrust_body_of(msg) == pytest.approx((0.1, 0.0, -0.45))
    assert om.from_attitude_target(msg, om.thrust_body_of(msg)).thrust == pytest.approx(0.45)
    assert om.thrust_body_of(attitude(0)) == (0.0, 0.0, 0.0), "no extension bytes: zeros"


def test_the_attitude_target_layout_is_pymavlinks_plus_the_thrust_body_extension():
    packed = M.MAVLink_set_attitude_target_message(0, 1, 1, 0xFF, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.5).pack(
        M.MAVLink(None, 255, 190))
    assert packed[1] == om.SET_ATTITUDE_TARGET_BASE_LEN, "type_mask, the last base byte, set: nothing trimmed"
    assert om.SET_ATTITUDE_TARGET_WIRE.size == om.SET_ATTITUDE_TARGET_BASE_LEN + 12, "thrust_body: 3 floats"


def test_ignored_infinite_rates_do_not_refuse_an_attitude():
    inf = math.inf
    sp = om.from_attitude_target(attitude(ALL_RATES_IGNORED, q=q_yaw(0.2), rates=(inf, -inf, inf)))
    assert sp.kind == ATTITUDE and math.isnan(sp.yawspeed_rad_s), sp
    used = om.from_attitude_target(attitude(M.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                                            | M.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE, rates=(0.0, 0.0, inf)))
    assert isinstance(used, om.Rejected) and used.category == "non_finite", "the yaw rate is its feed-forward"


def test_thrust_is_limited_to_zero_one_and_the_quaternion_normalised():
    assert om.from_attitude_target(attitude(ALL_RATES_IGNORED, thrust=1.7)).thrust == 1.0
    assert om.from_attitude_target(attitude(ALL_RATES_IGNORED, thrust=-0.3)).thrust == 0.0
    sp = om.from_attitude_target(attitude(ALL_RATES_IGNORED, q=(1.05, 0.0, 0.0, 0.0)))
    assert np.linalg.norm(sp.q_ned_frd) == pytest.approx(1.0) and sp.q_ned_frd[0] == pytest.approx(1.0)


@pytest.mark.parametrize("kwargs, category", [
    (dict(q=(0.0, 0.0, 0.0, 0.0)), "quaternion"),
    (dict(q=(NAN, 0.0, 0.0, 1.0)), "quaternion"),
    (dict(q=(2.0, 0.0, 0.0, 0.0)), "quaternion"),
    (dict(thrust=NAN), "thrust_nan"),
    (dict(thrust=math.inf), "non_finite"),
])
def test_broken_attitudes_are_refused(kwargs, category):
    sp = om.from_attitude_target(attitude(ALL_RATES_IGNORED, **kwargs))
    assert isinstance(sp, om.Rejected) and sp.category == category and sp.statustext == WARNING, sp


def test_rates_with_nan_or_inf_are_refused_and_nothing_set_is_dropped():
    nan_rates = om.from_attitude_target(attitude(M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE, rates=(NAN, 0.0, 0.0)))
    assert isinstance(nan_rates, om.Rejected) and nan_rates.category == "rates_nan", nan_rates
    inf_rates = om.from_attitude_target(attitude(M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE, rates=(0.0, math.inf, 0.0)))
    assert isinstance(inf_rates, om.Rejected) and inf_rates.category == "non_finite", inf_rates
    nothing = om.from_attitude_target(attitude(0xFF))
    assert isinstance(nothing, om.Rejected) and nothing.category == "attitude_empty" and nothing.statustext is None
