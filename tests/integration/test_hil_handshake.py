"""HIL handshake over real loopback sockets: the autopilot speaks first, then sensors flow."""

from pymavlink.dialects.v20 import common as mavlink

from scripted_autopilot import ScriptedAutopilot

FIRST_SENSOR_US = 4000      # the first HIL_SENSOR is stamped one sensor period after t = 0
FIELDS_UPDATED = 7167       # accel, gyro, mag, abs pressure, pressure alt, temperature
SILENCE_S = 0.5             # wall: how long the sim must stay quiet before the HEARTBEAT


def check_handshake(ap: ScriptedAutopilot) -> None:
    # anything but a HEARTBEAT must not open the link
    ap.send_actuators(0, [0.0] * 16, armed=False)
    ap.send_raw(mavlink.MAVLink_system_time_message(0, 0).pack(ap.mav))
    before = ap.listen(SILENCE_S)
    assert before == [], f"sim sent {len(before)} messages before any HEARTBEAT: {before[:3]}"
    ap.send_heartbeat()
    first = ap.wait_for("HIL_SENSOR", wall_timeout_s=5.0, reply=True, heartbeat=True)
    assert first.time_usec == FIRST_SENSOR_US, f"first HIL_SENSOR at {first.time_usec} us"
    assert first.fields_updated == FIELDS_UPDATED, f"fields_updated {first.fields_updated}"
    assert (first.get_srcSystem(), first.get_srcComponent()) == (1, mavlink.MAV_COMP_ID_IMU)
    last = ap.run_until(500_000, wall_timeout_s=20.0)
    assert last == 500_000, f"sensor stream reached {last} us, expected exactly 500000 us"


def test_udp_handshake(sitl_process, free_udp_port):
    port = free_udp_port()
    sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh")
    ap = ScriptedAutopilot(port)
    try:
        check_handshake(ap)
    finally:
        ap.close()


def test_tcp_handshake(sitl_process, free_tcp_port):
    port = free_tcp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh", "--tcp")
    assert "HIL TCP 127.0.0.1:%d" % port in sim.find_line("sitl ready:"), sim.text()
    ap = ScriptedAutopilot(port, tcp=True)
    try:
        check_handshake(ap)
    finally:
        ap.close()
    sim.wait_for_line(r"autopilot at 127\.0\.0\.1:\d+ disconnected", timeout_s=5.0)


def test_tcp_reconnect_takes_over_the_pending_step(sitl_process, free_tcp_port):
    port = free_tcp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh", "--tcp")
    first = ScriptedAutopilot(port, tcp=True)
    try:
        pending = first.run_until(400_000, wall_timeout_s=20.0)
    finally:
        first.close()                                     # the autopilot restarts
    sim.wait_for_line("disconnected", timeout_s=5.0)
    second = ScriptedAutopilot(port, tcp=True)
    try:
        second.send_heartbeat()
        msg = second.wait_for("HIL_SENSOR", wall_timeout_s=2.0, reply=False, heartbeat=False)
        assert msg.time_usec == pending, f"reconnected autopilot got {msg.time_usec}, pending {pending}"
        assert second.run_until(pending + 200_000, wall_timeout_s=20.0) == pending + 200_000
    finally:
        second.close()
