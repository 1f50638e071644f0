"""MANUAL_CONTROL over the MAVLink interface (autopilot/mavlink/manual_control_receiver.py): the axes
read as PX4's receiver reads them (x pitch, y roll, r yaw / 1000; z in [0, 1000] to a throttle in
[-1, 1], 500 centred), out-of-range values clamped and counted, INT16_MAX axes centred, another
system's message and every message during an injected RC signal failure dropped, nothing reaching
the commander then; a malformed (truncated) frame handled without a traceback; and the message as
MAVSDK 4.x and QGroundControl build it (virtual joystick; a real joystick's buttons and MAVLink 2
extension fields)."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.faults.injection import OFF, OK, RC_SIGNAL
from autopilot.mavlink.manual_control_receiver import AXIS_NOT_USED, sticks_from_manual_control
from mavlink_fake_app import DT_US, stepped_bench

bench = pytest.fixture(stepped_bench, name="bench")


def send(x=0, y=0, z=500, r=0, buttons=0, target=1):
    return lambda mav: mav.manual_control_send(target, x, y, z, r, buttons)


@pytest.mark.parametrize("fields, expected", [
    ((0, 0, 500, 0), (0.0, 0.0, 0.0, 0.0)),
    ((1000, -1000, 1000, 500), (1.0, -1.0, 0.5, 1.0)),
    ((-500, 250, 0, -1000), (-0.5, 0.25, -1.0, -1.0)),
    ((0, 0, 750, 0), (0.0, 0.0, 0.0, 0.5)),
])
def test_axes_map_as_px4_reads_them(fields, expected):
    sticks, clamped = sticks_from_manual_control(*fields)
    got = (sticks.pitch, sticks.roll, sticks.yaw, sticks.throttle)
    assert got == pytest.approx(expected) and not clamped, f"fields {fields}: {got}"


@pytest.mark.parametrize("fields, expected", [
    ((2000, 0, 500, 0), (1.0, 0.0, 0.0, 0.0)),
    ((0, -32768, 500, 0), (0.0, -1.0, 0.0, 0.0)),
    ((0, 0, -1000, 0), (0.0, 0.0, 0.0, -1.0)),          # a joystick sending z in [-1000, 1000]: bottom
    ((0, 0, 1500, 0), (0.0, 0.0, 0.0, 1.0)),
    ((0, 0, 500, 1001), (0.0, 0.0, 1.0, 0.0)),
])
def test_out_of_range_axes_are_clamped_and_flagged(fields, expected):
    sticks, clamped = sticks_from_manual_control(*fields)
    got = (sticks.pitch, sticks.roll, sticks.yaw, sticks.throttle)
    assert got == pytest.approx(expected) and clamped, f"fields {fields}: {got}"


def test_an_axis_marked_not_used_reads_centred():
    sticks, clamped = sticks_from_manual_control(AXIS_NOT_USED, AXIS_NOT_USED, AXIS_NOT_USED, AXIS_NOT_USED)
    assert (sticks.pitch, sticks.roll, sticks.yaw, sticks.throttle) == (0.0, 0.0, 0.0, 0.0) and not clamped


def test_manual_control_reaches_the_commander_with_its_time_and_source(bench):
    bench.exchange(send(x=300, y=-200, z=800, r=100, buttons=5))
    (sticks, t_us, source), = bench.app.commander.manual_inputs
    assert (sticks.pitch, sticks.roll, sticks.throttle, sticks.yaw, sticks.buttons) == pytest.approx(
        (0.3, -0.2, 0.6, 0.1, 5))
    assert t_us == bench.app.t_us - DT_US, "stamped at the poll that read it"
    assert source == ("gcs", 255, 190), source
    assert bench.iface.stats()["manual_control"] == {"accepted": 1, "clamped": 0, "dropped": {}}


def test_out_of_range_values_are_counted_not_refused(bench):
    bench.exchange(send(x=5000, z=-3))
    (sticks, _, _), = bench.app.commander.manual_inputs
    assert sticks.pitch == 1.0 and sticks.throttle == -1.0
    assert bench.iface.stats()["manual_control"]["clamped"] == 1 and bench.iface.handler_errors == 0


def test_another_systems_manual_control_is_ignored_broadcast_is_ours(bench):
    bench.exchange(send(target=7))
    assert bench.app.commander.manual_inputs == []
    assert bench.iface.stats()["manual_control"]["dropped"] == {"other_system": 1}
    bench.exchange(send(target=0))
    assert len(bench.app.commander.manual_inputs) == 1


def test_an_injected_rc_signal_failure_drops_every_sample_until_cleared(bench):
    assert bench.app.faults.request(True, RC_SIGNAL, OFF, 0).text == "Failure injected: RC signal off"
    bench.exchange(send())
    bench.exchange(send())
    assert bench.app.commander.manual_inputs == []
    assert bench.iface.stats()["manual_control"]["dropped"] == {"rc_signal_failure": 2}
    assert bench.app.faults.request(True, RC_SIGNAL, OK, 0).text == "Failure cleared: RC signal ok"
    bench.exchange(send())
    assert len(bench.app.commander.manual_inputs) == 1


def test_a_sample_the_commander_does_not_take_is_counted(bench):
    bench.app.commander.manual_taken = False
    bench.exchange(send())
    assert bench.iface.stats()["manual_control"] == {"accepted": 0, "clamped": 0, "dropped": {"not_taken": 1}}


def test_a_truncated_manual_control_frame_is_no_traceback(bench):
    mav = bench.client.mav
    msg = mavlink.MAVLink_manual_control_message(1, 0, 0, 0, 0, 0)
    frame = bytearray(msg.pack(mav))
    bench.client.send_raw(bytes(frame[:8]))            # header and a few payload bytes, no CRC
    bench.step(2)
    assert bench.iface.handler_errors == 0 and bench.app.commander.manual_inputs == []


def mavsdk_axis(value: float) -> int:
    """MAVSDK 4.x ManualControlImpl::set_manual_control_input: static_cast<int16_t>(value * 1000),
    truncation toward zero, after refusing x, y, r outside [-1, 1] and z outside [0, 1]."""
    return int(value * 1000)


def test_manual_control_as_mavsdk_sends_it_is_read_as_px4_reads_it(bench):
    # MAVSDK: target = the vehicle's system id, buttons 0, buttons2 0, enabled_extensions 0, s = t = 0
    # (src/mavsdk/plugins/manual_control/manual_control_impl.cpp), MAVLink 2; z is MAVSDK's [0, 1] throttle
    x, y, z, r = 0.6, -0.25, 0.9, 0.333
    bench.exchange(lambda mav: mav.manual_control_send(1, mavsdk_axis(x), mavsdk_axis(y), mavsdk_axis(z), mavsdk_axis(r),
                                                       0, 0, 0, 0, 0))
    (sticks, _, _), = bench.app.commander.manual_inputs
    got = (sticks.pitch, sticks.roll, sticks.throttle, sticks.yaw, sticks.buttons)
    assert got == pytest.approx((0.6, -0.25, 0.8, 0.333, 0)), f"MAVSDK ({x}, {y}, {z}, {r}) read as {got}"
    assert bench.iface.stats()["manual_control"] == {"accepted": 1, "clamped": 0, "dropped": {}}


def qgc_manual_control(mav, roll, pitch, yaw, thrust, buttons=0, buttons2=0, extensions=(math.nan,) * 8):
    """MANUAL_CONTROL as QGroundControl's Vehicle::sendJoystickDataThreadSafe packs it: target = the
    vehicle's system id, x = pitch, y = roll, z = thrust, r = yaw, each x 1000 (float -> int16), the
    buttons as two 16-bit words, and for each extension value (pitch-only s, roll-only t, aux1..6) that
    is not NaN its bit in enabled_extensions and its value x 1000 (0 when NaN). The virtual joystick
    (Vehicle::virtualTabletJoystickValue) passes buttons 0, 0 and all eight extensions NaN."""
    enabled, values = 0, []
    for i, value in enumerate(extensions):
        if not math.isnan(value):
            enabled |= 1 << i
        values.append(0 if math.isnan(value) else int(value * 1000))
    mav.manual_control_send(1, int(pitch * 1000), int(roll * 1000), int(thrust * 1000), int(yaw * 1000),
                            buttons, buttons2, enabled, *values)


def test_qgc_virtual_joystick_sticks_are_read_as_px4_reads_them(bench):
    # the thumb pads: roll right 0.4, pitch forward 0.7, yaw left 0.2, thrust 0.25 of QGC's [0, 1] for PX4
    bench.exchange(lambda mav: qgc_manual_control(mav, roll=0.4, pitch=0.7, yaw=-0.2, thrust=0.25))
    (sticks, _, source), = bench.app.commander.manual_inputs
    got = (sticks.pitch, sticks.roll, sticks.yaw, sticks.throttle, sticks.buttons)
    assert got == pytest.approx((0.7, 0.4, -0.2, -0.5, 0)), f"QGC virtual joystick read as {got}"
    assert bench.iface.stats()["manual_control"] == {"accepted": 1, "clamped": 0, "dropped": {}}


def test_qgc_joystick_buttons_and_mavlink2_extensions_are_carried_or_ignored_as_px4_does(bench):
    # a real joystick through QGC: buttons in both words, all eight extensions set, aux values at the
    # edges and beyond; PX4 keeps `buttons` only and does not fly s, t or aux: the sticks are unchanged
    extensions = (0.5, -0.5, 1.0, -1.0, 0.0, 0.3, 32.0, -32.0)
    bench.exchange(lambda mav: qgc_manual_control(mav, roll=-1.0, pitch=0.0, yaw=1.0, thrust=1.0, buttons=0x8001,
                                                  buttons2=0xFFFF, extensions=extensions))
    (sticks, _, _), = bench.app.commander.manual_inputs
    got = (sticks.pitch, sticks.roll, sticks.yaw, sticks.throttle, sticks.buttons)
    assert got == pytest.approx((0.0, -1.0, 1.0, 1.0, 0x8001)), f"QGC joystick with extensions read as {got}"
    assert bench.iface.stats()["manual_control"] == {"accepted": 1, "clamped": 0, "dropped": {}}
    assert bench.iface.handler_errors == 0

