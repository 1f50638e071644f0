"""Offboard over the MAVLink interface (autopilot/mavlink/offboard_receiver.py): setpoints reach the
commander with their arrival time, messages for another system or component do not, rejected ones
change nothing and are reported at most once per category per 5 s; OFFBOARD by DO_SET_MODE (PX4's
TEMPORARILY_REJECTED without a stream), the HEARTBEAT during the loss failsafe, and the
POSITION_TARGET_LOCAL_NED / _GLOBAL_INT echoes."""
from __future__ import annotations

import math
from dataclasses import replace

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot import events as ev
from autopilot.commander.px4_modes import MAIN_OFFBOARD, FLAG_CUSTOM_MODE_ENABLED, decode_custom_mode
from autopilot.mavlink.offboard_receiver import REPORT_INTERVAL_US
from commander_fakes import HOME
from fly_bench import FlyBench, texts
from mavlink_fake_app import DT_US, of_type, stepped_bench
from offboard_masks import POS_ONLY

M = mavlink
NAN = math.nan
bench = pytest.fixture(stepped_bench, name="bench")


def send_position(mav, x=1.0, y=2.0, z=-3.0, frame=M.MAV_FRAME_LOCAL_NED, target=(1, 1), yaw=0.5):
    mav.set_position_target_local_ned_send(0, target[0], target[1], frame, POS_ONLY, x, y, z, 0, 0, 0, 0, 0, 0, yaw, 0)


def test_a_setpoint_reaches_the_commander_with_its_arrival_time(bench):
    bench.exchange(send_position)
    (setpoint, t_us), = bench.app.commander.offboard_setpoints
    assert setpoint.pos_ned_m == pytest.approx((1.0, 2.0, -3.0)) and setpoint.yaw_rad == pytest.approx(0.5)
    assert t_us == bench.app.t_us - DT_US, "stamped at the poll that read it"
    assert bench.iface.stats()["offboard"] == {"accepted": 1, "rejected": {}}


@pytest.mark.parametrize("target, why", [((7, 1), "other_system"), ((1, 42), "other_component")])
def test_setpoints_for_another_system_or_component_are_ignored_and_counted(bench, target, why):
    bench.exchange(lambda mav: send_position(mav, target=target))
    bench.exchange(lambda mav: mav.set_attitude_target_send(0, target[0], target[1], 7, [1, 0, 0, 0], 0, 0, 0, 0.5))
    assert bench.app.commander.offboard_setpoints == [] and bench.iface.ignored.get(why) == 2, bench.iface.ignored
    bench.exchange(lambda mav: send_position(mav, target=(0, 0)))            # broadcast: ours
    assert len(bench.app.commander.offboard_setpoints) == 1


def test_a_rejection_is_counted_always_and_reported_once_per_interval(bench):
    statustexts = []
    for _ in range(30):                                                        # 20 Hz for 1.5 s
        msgs = bench.exchange(lambda mav: send_position(mav, frame=M.MAV_FRAME_LOCAL_OFFSET_NED), n=12)
        statustexts += of_type(msgs, "STATUSTEXT")
    assert texts(statustexts) == ["SET_POSITION_TARGET_LOCAL_NED coordinate frame 7 unsupported"], texts(statustexts)
    assert statustexts[0].severity == ev.CRITICAL
    assert bench.iface.stats()["offboard"]["rejected"] == {"frame": 30}
    bench.step(int(REPORT_INTERVAL_US / DT_US))
    again = bench.exchange(lambda mav: send_position(mav, frame=M.MAV_FRAME_LOCAL_OFFSET_NED))
    assert len(texts(of_type(again, "STATUSTEXT"))) == 1, "5 s of sim time later the next one is reported"
    assert bench.app.commander.offboard_setpoints == [] and bench.iface.handler_errors == 0


def test_bad_values_change_nothing_and_break_nothing(bench):
    inf = math.inf
    bad = [
        lambda mav: send_position(mav, x=inf),
        lambda mav: mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0xFFFF, *[0.0] * 11),
        lambda mav: mav.set_position_target_local_ned_send(0, 1, 1, 255, 0, *[NAN] * 11),
        lambda mav: mav.set_position_target_global_int_send(0, 1, 1, M.MAV_FRAME_GLOBAL_INT, POS_ONLY, 2**31 - 1,
                                                            -2**31, NAN, 0, 0, 0, 0, 0, 0, 0, 0),
        lambda mav: mav.set_attitude_target_send(0, 1, 1, 7, [0, 0, 0, 0], 0, 0, 0, 0.5),
        lambda mav: mav.set_attitude_target_send(0, 1, 1, 128, [1, 0, 0, 0], NAN, inf, 0, NAN),
    ]
    for send in bad:
        bench.exchange(send)
    raw = bytearray(M.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, POS_ONLY, *[0.0] * 11)
                    .pack(M.MAVLink(None, 255, 190)))
    bench.client.send_raw(bytes(raw[:20]))                                     # truncated frame
    bench.step(2)
    stats = bench.iface.stats()
    assert bench.app.commander.offboard_setpoints == [], bench.app.commander.offboard_setpoints
    assert stats["handler_errors"] == 0 and sum(stats["offboard"]["rejected"].values()) == len(bad), stats["offboard"]
    assert stats["rx"]["truncated_frames"] == 1, stats["rx"]


def test_nan_fields_are_not_set_and_the_thrust_body_extension_is_read(bench):
    bench.exchange(lambda mav: send_position(mav, z=NAN))
    setpoint, _ = bench.app.commander.offboard_setpoints[-1]
    assert math.isnan(setpoint.pos_ned_m[2]) and setpoint.pos_ned_m[0] == pytest.approx(1.0), setpoint
    bench.exchange(lambda mav: mav.set_attitude_target_send(0, 1, 1, 7, [1, 0, 0, 0], 0, 0, 0, 0.4))
    setpoint, _ = bench.app.commander.offboard_setpoints[-1]
    assert setpoint.kind == "attitude" and setpoint.thrust == pytest.approx(0.4), setpoint


# ---------------------------------------------------------------- with the real commander
@pytest.fixture
def fly():
    b = FlyBench({"COM_OBL_RC_ACT": 5})
    yield b
    b.close()


def stream_s(fly, seconds: float, send=send_position) -> list:
    """Fly while the client streams at 20 Hz; what it received."""
    got = []
    for k in range(int(round(seconds * 250))):
        if k % 12 == 0:
            send(fly.bench.client.mav)
        fly.rig.step()
        got.extend(fly.bench.step())
    return got


def test_do_set_mode_offboard_armed_without_a_stream_is_temporarily_rejected(fly):
    assert fly.cmd.request_arm().ok
    result, st = fly.command(M.MAV_CMD_DO_SET_MODE, FLAG_CUSTOM_MODE_ENABLED, MAIN_OFFBOARD, 0)
    assert result == M.MAV_RESULT_TEMPORARILY_REJECTED, (result, texts(st))
    assert texts(st, ev.CRITICAL) == ["Switching to Offboard is currently not available: No offboard signal"], texts(st)
    stream_s(fly, 0.2)
    result, st = fly.command(M.MAV_CMD_DO_SET_MODE, FLAG_CUSTOM_MODE_ENABLED, MAIN_OFFBOARD, 0)
    assert result == M.MAV_RESULT_ACCEPTED and fly.cmd.mode_name == "OFFBOARD", texts(st)


def test_heartbeat_is_critical_during_the_loss_failsafe_and_active_again_after(fly):
    stream_s(fly, 0.2)
    assert fly.cmd.request_mode(MAIN_OFFBOARD).ok and fly.cmd.request_arm().ok
    got = stream_s(fly, 3.0)
    hb = of_type(got, "HEARTBEAT")[-1]
    assert decode_custom_mode(hb.custom_mode).main_mode == MAIN_OFFBOARD and hb.system_status == M.MAV_STATE_ACTIVE, hb
    got = fly.run_s(2.5)                                                       # no setpoints: lost after 1 s
    assert fly.cmd.mode_name == "AUTO.LOITER"
    assert of_type(got, "HEARTBEAT")[-1].system_status == M.MAV_STATE_CRITICAL
    assert any(t.startswith("Failsafe: offboard signal lost") for t in texts(of_type(got, "STATUSTEXT")))
    got = stream_s(fly, 2.5)
    assert fly.cmd.mode_name == "OFFBOARD" and of_type(got, "HEARTBEAT")[-1].system_status == M.MAV_STATE_ACTIVE


def test_position_targets_echo_the_setpoint_flown(fly):
    stream_s(fly, 0.2)
    assert fly.cmd.request_mode(MAIN_OFFBOARD).ok and fly.cmd.request_arm().ok
    stream_s(fly, 1.0)
    app = fly.bench.app
    app.core.outputs = replace(app.core.outputs, mode="flying", vel_sp_ned_m_s=(0.3, 0.6, -0.9))
    app.core.estimate = replace(app.core.estimate, origin=HOME)
    got = stream_s(fly, 1.5)
    local = of_type(got, "POSITION_TARGET_LOCAL_NED")[-1]
    assert (local.x, local.y, local.z) == pytest.approx((1.0, 2.0, -3.0)) and local.vx == pytest.approx(0.3), local
    assert local.coordinate_frame == M.MAV_FRAME_LOCAL_NED
    glob = of_type(got, "POSITION_TARGET_GLOBAL_INT")[-1]
    lat, lon, alt = HOME.to_geodetic((1.0, 2.0, -3.0))
    assert (glob.lat_int, glob.lon_int) == (round(lat * 1e7), round(lon * 1e7)) and glob.alt == pytest.approx(alt), glob
    assert glob.coordinate_frame == M.MAV_FRAME_GLOBAL_INT
    level = lambda mav: mav.set_attitude_target_send(0, 1, 1, 7, [1.0, 0.0, 0.0, 0.0], 0, 0, 0, 0.5)
    stream_s(fly, 0.1, send=level)                     # the commander flies the attitude from its next step
    got = stream_s(fly, 1.5, send=level)
    assert fly.cmd.setpoint.flies_attitude and of_type(got, "ATTITUDE_TARGET"), "an attitude setpoint is flown"
    assert not of_type(got, "POSITION_TARGET_LOCAL_NED") and not of_type(got, "POSITION_TARGET_GLOBAL_INT"), \
        "no position controller runs with an attitude setpoint (PX4 sends neither then)"
