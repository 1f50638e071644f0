"""COMMAND_LONG / COMMAND_INT / SET_MODE: one ACK each, refusals with a STATUSTEXT reason."""
import math

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.identity import CAPABILITIES
from autopilot.commander.px4_modes import FLAG_CUSTOM_MODE_ENABLED, MAIN_AUTO, SUB_AUTO_RTL
from mavlink_fake_app import HOME_ALT_M, HOME_LAT_DEG, HOME_LON_DEG, Bench, of_type
from dataclasses import replace

M = mavlink
NAN = float("nan")


@pytest.fixture
def bench():
    b = Bench()
    b.step(1)
    b.client.drain()
    yield b
    b.close()


def command(bench, cmd, *params, target=(1, 1), as_int=False, frame=M.MAV_FRAME_GLOBAL_INT):
    p = list(params) + [NAN] * (7 - len(params))
    if as_int:
        x = 0 if p[4] != p[4] else int(p[4])
        y = 0 if p[5] != p[5] else int(p[5])
        send = lambda mav: mav.command_int_send(target[0], target[1], frame, cmd, 0, 0, p[0], p[1], p[2], p[3], x, y, p[6])
    else:
        send = lambda mav: mav.command_long_send(target[0], target[1], cmd, 0, *p)
    msgs = bench.exchange(send)
    return of_type(msgs, "COMMAND_ACK"), of_type(msgs, "STATUSTEXT"), msgs


def single_ack(acks, cmd):
    assert len(acks) == 1, acks
    assert acks[0].command == cmd and acks[0].target_system == 255 and acks[0].target_component == 190, acks[0]
    return acks[0].result


def test_arm_and_disarm_reach_the_commander(bench):
    acks, _, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert single_ack(acks, M.MAV_CMD_COMPONENT_ARM_DISARM) == M.MAV_RESULT_ACCEPTED
    acks, _, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
    assert single_ack(acks, M.MAV_CMD_COMPONENT_ARM_DISARM) == M.MAV_RESULT_ACCEPTED
    assert bench.app.commander.calls == [("arm", False), ("disarm", True)], bench.app.commander.calls


def test_commander_refusal_is_denied_with_exactly_one_statustext(bench):
    bench.app.commander.refuse["arm"] = "Arming denied: GPS fix: no GPS data"
    acks, texts, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert single_ack(acks, M.MAV_CMD_COMPONENT_ARM_DISARM) == M.MAV_RESULT_DENIED
    assert [t.text for t in texts] == ["Arming denied: GPS fix: no GPS data"], texts


def test_commander_refusal_without_its_own_event_still_gets_a_reason(bench):
    acks, texts, _ = command(bench, M.MAV_CMD_DO_SET_MODE, FLAG_CUSTOM_MODE_ENABLED, 1, 0)   # MANUAL
    assert single_ack(acks, M.MAV_CMD_DO_SET_MODE) == M.MAV_RESULT_DENIED
    assert len(texts) == 1 and "MANUAL" in texts[0].text and "not supported" in texts[0].text, texts


@pytest.mark.parametrize("p1", [NAN, 2.0, 0.5, -1.0, math.inf])
def test_arm_with_bad_param1_is_denied_without_calling_the_commander(bench, p1):
    acks, texts, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, p1)
    assert single_ack(acks, M.MAV_CMD_COMPONENT_ARM_DISARM) == M.MAV_RESULT_DENIED
    assert texts and "param1" in texts[0].text, texts
    assert bench.app.commander.calls == []


def test_takeoff_amsl_nan_and_relative_frames(bench):
    acks, _, _ = command(bench, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, HOME_ALT_M + 10)
    assert single_ack(acks, M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_ACCEPTED
    acks, _, _ = command(bench, M.MAV_CMD_NAV_TAKEOFF)                        # all NaN: MIS_TAKEOFF_ALT
    assert single_ack(acks, M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_ACCEPTED
    acks, _, _ = command(bench, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 7.0, as_int=True,
                         frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    assert single_ack(acks, M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_ACCEPTED
    calls = bench.app.commander.calls
    assert calls[0] == ("takeoff", pytest.approx(HOME_ALT_M + 10)) and math.isnan(calls[1][1]), calls
    assert calls[2] == ("takeoff", pytest.approx(HOME_ALT_M + 7.0)), calls


@pytest.mark.parametrize("alt, frame, words", [
    (math.inf, M.MAV_FRAME_GLOBAL_INT, "not finite"),
    (20000.0, M.MAV_FRAME_GLOBAL_INT, "outside"),
    (10.0, M.MAV_FRAME_LOCAL_NED, "frame"),
])
def test_takeoff_bad_altitude_or_frame_is_denied(bench, alt, frame, words):
    acks, texts, _ = command(bench, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt, as_int=True, frame=frame)
    assert single_ack(acks, M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_DENIED
    assert texts and words in texts[0].text, texts
    assert bench.app.commander.calls == []


def test_relative_takeoff_without_home_is_denied(bench):
    bench.app.commander.status = replace(bench.app.commander.status, home=None)
    acks, texts, _ = command(bench, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0, as_int=True,
                             frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    assert single_ack(acks, M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_DENIED and "home" in texts[0].text


def test_land_and_rtl(bench):
    for cmd, call in ((M.MAV_CMD_NAV_LAND, "land"), (M.MAV_CMD_NAV_RETURN_TO_LAUNCH, "rtl")):
        acks, _, _ = command(bench, cmd)
        assert single_ack(acks, cmd) == M.MAV_RESULT_ACCEPTED
        assert bench.app.commander.calls[-1] == (call,)


def test_do_set_mode_as_pymavlink_sends_it(bench):
    base, main, sub = mavutil.px4_map["RTL"]
    acks, _, _ = command(bench, M.MAV_CMD_DO_SET_MODE, base, main, sub)
    assert single_ack(acks, M.MAV_CMD_DO_SET_MODE) == M.MAV_RESULT_ACCEPTED
    assert bench.app.commander.calls == [("mode", MAIN_AUTO, SUB_AUTO_RTL)]


@pytest.mark.parametrize("base, main, sub, words", [
    (FLAG_CUSTOM_MODE_ENABLED, 42, 0, "no mode"),
    (FLAG_CUSTOM_MODE_ENABLED, 4, 7, "no mode"),
    (M.MAV_MODE_MANUAL_ARMED, 1, 0, "custom modes"),
    (FLAG_CUSTOM_MODE_ENABLED, NAN, 0, "whole numbers"),
    (FLAG_CUSTOM_MODE_ENABLED, 3.5, 0, "whole numbers"),
    (300, 3, 0, "whole numbers"),
])
def test_set_mode_to_a_mode_that_does_not_exist_is_denied(bench, base, main, sub, words):
    acks, texts, _ = command(bench, M.MAV_CMD_DO_SET_MODE, base, main, sub)
    assert single_ack(acks, M.MAV_CMD_DO_SET_MODE) == M.MAV_RESULT_DENIED
    assert texts and words in texts[0].text, texts
    assert bench.app.commander.calls == []


def test_set_mode_message_gets_an_ack_too(bench):
    msgs = bench.exchange(lambda mav: mav.set_mode_send(1, FLAG_CUSTOM_MODE_ENABLED, (4 << 16) | (6 << 24)))
    acks = of_type(msgs, "COMMAND_ACK")
    assert len(acks) == 1 and acks[0].command == M.MAV_CMD_DO_SET_MODE and acks[0].result == M.MAV_RESULT_ACCEPTED
    assert bench.app.commander.calls == [("mode", 4, 6)]


def test_unknown_command_is_unsupported_without_statustext(bench):
    acks, texts, _ = command(bench, M.MAV_CMD_DO_SET_SERVO, 1, 1500)
    assert single_ack(acks, M.MAV_CMD_DO_SET_SERVO) == M.MAV_RESULT_UNSUPPORTED and not texts


def test_reposition_long_and_int_reach_the_commander(bench):
    lat, lon = HOME_LAT_DEG + 1e-4, HOME_LON_DEG
    acks, _, _ = command(bench, M.MAV_CMD_DO_REPOSITION, 5.0, 1, 0, 90.0, lat, lon, HOME_ALT_M + 20.0)
    assert single_ack(acks, M.MAV_CMD_DO_REPOSITION) == M.MAV_RESULT_ACCEPTED
    acks, _, _ = command(bench, M.MAV_CMD_DO_REPOSITION, -1.0, 1, 0, NAN, lat * 1e7, lon * 1e7, 7.0, as_int=True,
                         frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    assert single_ack(acks, M.MAV_CMD_DO_REPOSITION) == M.MAV_RESULT_ACCEPTED
    calls = bench.app.commander.calls
    assert calls[0][:5] == ("reposition", pytest.approx(lat), pytest.approx(lon), pytest.approx(HOME_ALT_M + 20.0),
                            5.0) and calls[0][5] == pytest.approx(math.radians(90.0)), calls
    assert calls[1][1] == pytest.approx(lat, abs=1e-7) and calls[1][3] == pytest.approx(HOME_ALT_M + 7.0), calls
    assert calls[1][4] == -1.0 and math.isnan(calls[1][5]), calls


def test_reposition_to_a_bad_location_is_denied_with_a_reason(bench):
    acks, texts, _ = command(bench, M.MAV_CMD_DO_REPOSITION, 5.0, 1, 0, NAN, 95.0, 8.5, NAN)
    assert single_ack(acks, M.MAV_CMD_DO_REPOSITION) == M.MAV_RESULT_DENIED
    assert any("reposition" in t.text and "not valid" in t.text for t in texts), [t.text for t in texts]
    assert bench.app.commander.calls == []


def test_commands_for_other_systems_or_components_are_ignored_and_counted(bench):
    acks, _, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target=(7, 1))
    assert acks == [] and bench.iface.ignored.get("other_system") == 1
    acks, _, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target=(1, 100))
    assert acks == [] and bench.iface.ignored.get("other_component") == 1
    acks, _, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target=(0, 0))   # broadcast: ours
    assert single_ack(acks, M.MAV_CMD_COMPONENT_ARM_DISARM) == M.MAV_RESULT_ACCEPTED
    assert bench.app.commander.calls == [("arm", False)]


def test_autopilot_version_by_request_message_and_capabilities_command(bench):
    for cmd, params in ((M.MAV_CMD_REQUEST_MESSAGE, (148,)), (M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, (1,))):
        acks, _, msgs = command(bench, cmd, *params)
        assert single_ack(acks, cmd) == M.MAV_RESULT_ACCEPTED
        av = of_type(msgs, "AUTOPILOT_VERSION")
        assert len(av) == 1, msgs
        caps = av[0].capabilities
        assert caps == CAPABILITIES and caps & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        assert caps & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
        mission_caps = (M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                        | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
        assert caps & mission_caps == mission_caps, hex(caps)    # as PX4 (MAVSDK needs MISSION_INT)
        offboard_caps = (M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                         | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)
        assert caps & offboard_caps == offboard_caps, hex(caps)  # the offboard setpoint messages
        assert not caps & (M.MAV_PROTOCOL_CAPABILITY_FTP | M.MAV_PROTOCOL_CAPABILITY_TERRAIN), hex(caps)
        assert av[0].uid != 0 and av[0].flight_sw_version == (1 << 24) | (14 << 16), hex(av[0].flight_sw_version)
        assert av[0].middleware_sw_version == 1 << 16, hex(av[0].middleware_sw_version)    # mavsitl 0.1.0


def test_request_message_for_stream_messages_and_home_before_it_exists(bench):
    acks, _, msgs = command(bench, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HOME_POSITION)
    assert single_ack(acks, M.MAV_CMD_REQUEST_MESSAGE) == M.MAV_RESULT_ACCEPTED and of_type(msgs, "HOME_POSITION")
    bench.app.commander.status = replace(bench.app.commander.status, home=None)
    acks, texts, msgs = command(bench, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HOME_POSITION)
    assert single_ack(acks, M.MAV_CMD_REQUEST_MESSAGE) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert not of_type(msgs, "HOME_POSITION") and not texts
    acks, _, _ = command(bench, M.MAV_CMD_REQUEST_MESSAGE, 395)    # COMPONENT_INFORMATION
    assert single_ack(acks, M.MAV_CMD_REQUEST_MESSAGE) == M.MAV_RESULT_UNSUPPORTED
    acks, texts, _ = command(bench, M.MAV_CMD_REQUEST_MESSAGE, NAN)
    assert single_ack(acks, M.MAV_CMD_REQUEST_MESSAGE) == M.MAV_RESULT_DENIED and texts


def test_protocol_version_reply_is_a_valid_mavlink2_frame(bench):
    bench.client.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 300, 0, 0, 0, 0, 0, 0)
    bench.app.t_us += 4000
    bench.iface.poll(bench.app.t_us)
    raws = []
    while True:
        try:
            raws.append(bench.client.sock.recvfrom(4096)[0])
        except BlockingIOError:
            break
    frames = [r for r in raws if r[0] == 0xFD and r[7] | (r[8] << 8) | (r[9] << 16) == 300]
    assert len(frames) == 1, [r[:10].hex() for r in raws]
    from pymavlink.generator.mavcrc import x25crc
    f = frames[0]
    crc = x25crc(f[1:-2])
    crc.accumulate(bytes([217]))
    assert crc.crc == int.from_bytes(f[-2:], "little"), f.hex()
    assert int.from_bytes(f[10:12], "little") == 200      # version: MAVLink 2


def test_set_and_get_message_interval(bench):
    acks, _, _ = command(bench, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 20_000)
    assert single_ack(acks, M.MAV_CMD_SET_MESSAGE_INTERVAL) == M.MAV_RESULT_ACCEPTED
    n = len(of_type(bench.step(250), "ATTITUDE"))
    assert 49 <= n <= 51, n
    acks, _, msgs = command(bench, M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE)
    mi = of_type(msgs, "MESSAGE_INTERVAL")
    assert single_ack(acks, M.MAV_CMD_GET_MESSAGE_INTERVAL) == M.MAV_RESULT_ACCEPTED
    assert mi and mi[0].interval_us == 20_000, mi
    acks, _, _ = command(bench, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -1)
    assert single_ack(acks, M.MAV_CMD_SET_MESSAGE_INTERVAL) == M.MAV_RESULT_ACCEPTED
    assert not of_type(bench.step(250), "ATTITUDE")
    acks, texts, _ = command(bench, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -5)
    assert single_ack(acks, M.MAV_CMD_SET_MESSAGE_INTERVAL) == M.MAV_RESULT_DENIED and texts
    acks, _, _ = command(bench, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HIGHRES_IMU, 10_000)
    assert single_ack(acks, M.MAV_CMD_SET_MESSAGE_INTERVAL) == M.MAV_RESULT_UNSUPPORTED


def test_set_home_here_or_at_a_location(bench):
    acks, _, _ = command(bench, M.MAV_CMD_DO_SET_HOME, 1)
    assert single_ack(acks, M.MAV_CMD_DO_SET_HOME) == M.MAV_RESULT_ACCEPTED
    est = bench.app.core.estimate
    assert bench.app.commander.calls[-1] == ("set_home", est.lat_deg, est.lon_deg, est.alt_m)
    acks, _, _ = command(bench, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 473977000, 85456000, 500.0, as_int=True)
    assert single_ack(acks, M.MAV_CMD_DO_SET_HOME) == M.MAV_RESULT_ACCEPTED
    assert bench.app.commander.calls[-1] == ("set_home", pytest.approx(47.3977), pytest.approx(8.5456), 500.0)
    acks, texts, _ = command(bench, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 91.0, 0.0, 10.0)
    assert single_ack(acks, M.MAV_CMD_DO_SET_HOME) == M.MAV_RESULT_DENIED and texts


def test_timesync_request_is_answered_with_sim_time(bench):
    msgs = bench.exchange(lambda mav: mav.timesync_send(0, 123456789), n=1)
    ts = of_type(msgs, "TIMESYNC")
    assert len(ts) == 1 and ts[0].ts1 == 123456789 and ts[0].tc1 == bench.app.t_us * 1000, ts
    assert not of_type(bench.exchange(lambda mav: mav.timesync_send(5, 1), n=1), "TIMESYNC")


def test_version_words_in_px4_layout():
    from autopilot.mavlink.identity import parse_version, version_word
    assert version_word(1, 14, 3, 255) == 0x010E03FF
    assert parse_version("0.1.0") == (0, 1, 0) and parse_version("2.10rc1+g1234") == (2, 10, 0)
    with pytest.raises(ValueError):
        version_word(256, 0, 0)


def test_a_failing_commander_gets_failed_ack_not_silence(bench):
    def broken(force=False):
        raise RuntimeError("bug")
    bench.app.commander.request_arm = broken
    acks, texts, _ = command(bench, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert single_ack(acks, M.MAV_CMD_COMPONENT_ARM_DISARM) == M.MAV_RESULT_FAILED
    assert texts and "internal error" in "".join(t.text for t in texts) and bench.iface.handler_errors == 1
