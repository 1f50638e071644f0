"""HIL message rates per second of sim time, fields_updated, and SET_MESSAGE_INTERVAL."""

from collections import Counter

from pymavlink.dialects.v20 import common as mavlink

from scripted_autopilot import ScriptedAutopilot

SENSOR_PERIOD_US = 4000
STATE_ID = mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION


def per_sim_second(messages, first_s: int, last_s: int) -> dict[int, int]:
    """Messages counted per whole sim second [s, s+1) for s in first_s..last_s."""
    counts = Counter(m.time_usec // 1_000_000 for m in messages)
    return {s: counts.get(s, 0) for s in range(first_s, last_s + 1)}


def start(sitl_process, port: int) -> ScriptedAutopilot:
    sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh")
    return ScriptedAutopilot(port)


def test_default_rates_and_sensor_fields(sitl_process, free_udp_port):
    ap = start(sitl_process, free_udp_port())
    try:
        ap.run_until(4_000_000, wall_timeout_s=60.0)
    finally:
        ap.close()
    sensors = ap.messages["HIL_SENSOR"]
    steps = [b.time_usec - a.time_usec for a, b in zip(sensors, sensors[1:])]
    assert set(steps) == {SENSOR_PERIOD_US}, f"HIL_SENSOR time steps seen: {Counter(steps)}"
    bad_fields = Counter(m.fields_updated for m in sensors if m.fields_updated != 7167)
    assert not bad_fields, f"fields_updated other than 7167: {bad_fields}"
    for kind, hz in (("HIL_SENSOR", 250), ("HIL_GPS", 10), ("HIL_STATE_QUATERNION", 50)):
        rates = per_sim_second(ap.messages[kind], 1, 3)
        assert set(rates.values()) == {hz}, f"{kind} per sim second {rates}, expected {hz}"


def ack_for(ap: ScriptedAutopilot, msg_id: int, interval_us: float) -> int:
    ap.send_set_message_interval(msg_id, interval_us)
    ack = ap.wait_for("COMMAND_ACK", wall_timeout_s=5.0)
    assert ack.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, f"ack for command {ack.command}"
    assert (ack.target_system, ack.target_component) == (ap.mav.srcSystem, ap.mav.srcComponent)
    return ack.result


def test_set_message_interval_changes_state_rate(sitl_process, free_udp_port):
    ap = start(sitl_process, free_udp_port())
    try:
        ap.run_until(1_000_000, wall_timeout_s=30.0)
        assert ack_for(ap, STATE_ID, 10_000) == mavlink.MAV_RESULT_ACCEPTED
        t_100hz = ap.last_sensor_us
        ap.run_until(t_100hz + 2_000_000, wall_timeout_s=30.0)
        assert ack_for(ap, STATE_ID, -1) == mavlink.MAV_RESULT_ACCEPTED
        t_off = ap.last_sensor_us
        ap.run_until(t_off + 1_000_000, wall_timeout_s=30.0)
        assert ack_for(ap, STATE_ID, 0) == mavlink.MAV_RESULT_ACCEPTED   # 0: back to the default
        t_default = ap.last_sensor_us
        ap.run_until(t_default + 2_000_000, wall_timeout_s=30.0)
        denied = ack_for(ap, mavlink.MAVLINK_MSG_ID_HIL_SENSOR, 1000)
        unsupported = ack_for(ap, mavlink.MAVLINK_MSG_ID_ATTITUDE, 1000)
    finally:
        ap.close()
    states = ap.messages["HIL_STATE_QUATERNION"]

    def count(t0_us: int, t1_us: int) -> int:
        return sum(1 for m in states if t0_us <= m.time_usec < t1_us)

    # one whole sim second inside each phase, leaving the reply-latency step at its start
    s100 = t_100hz + 500_000
    assert count(s100, s100 + 1_000_000) == 100, f"after 10000 us: {count(s100, s100 + 1_000_000)}/s"
    s_off = t_off + 20_000
    assert count(s_off, s_off + 900_000) == 0, "HIL_STATE_QUATERNION still sent after -1"
    s50 = t_default + 500_000
    assert count(s50, s50 + 1_000_000) == 50, f"after 0 (default): {count(s50, s50 + 1_000_000)}/s"
    assert denied == mavlink.MAV_RESULT_DENIED, f"HIL_SENSOR interval result {denied}"
    assert unsupported == mavlink.MAV_RESULT_UNSUPPORTED, f"ATTITUDE interval result {unsupported}"
