"""Hostile and malformed HIL input: counted, ignored or clamped; the simulation is unaffected."""

import math
import random
import socket
import struct

from pymavlink.dialects.v20 import common as mavlink

from scripted_autopilot import ScriptedAutopilot, throttle_script, wobble_script

HOME_ALT_M = 488.0
RUN_US = 2_000_000
JUNK_KINDS = ("random", "truncated", "bad_crc", "bad_incompat", "unknown", "unhandled", "short")
# which summary counter each kind of junk datagram must increment, exactly once
EXPECTED_COUNTER = {"random": "bad_frame", "truncated": "truncated", "bad_crc": "bad_frame",
                    "bad_incompat": "bad_frame", "unknown": "unknown_message",
                    "unhandled": "unhandled_message", "short": "truncated"}


def actuator_frame(mav, throttle: float) -> bytes:
    msg = mavlink.MAVLink_hil_actuator_controls_message(
        0, [throttle] * 4 + [0.0] * 12, mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 1)
    return msg.pack(mav)


def junk_datagram(kind: str, mav, rng: random.Random) -> bytes:
    """One datagram of the given kind of bad input (none of them a valid actuator message)."""
    if kind == "random":        # noise without a MAVLink start marker
        return bytes(rng.choice([b for b in range(256) if b not in (0xFD, 0xFE)])
                     for _ in range(rng.randint(1, 200)))
    frame = actuator_frame(mav, 1.0)   # full throttle, armed: would change the flight if taken
    if kind == "truncated":
        return frame[:20]
    if kind == "bad_crc":
        return frame[:-1] + bytes([frame[-1] ^ 0x5A])
    if kind == "bad_incompat":  # an incompat flag pymavlink does not know
        return frame[:2] + bytes([0x02]) + frame[3:]
    if kind == "unknown":       # a well-formed MAVLink 2 frame with an unassigned message id
        payload = bytes(range(12))
        header = struct.pack("<BBBBBBB", 0xFD, len(payload), 0, 0, 0, 1, 1) + (0x7A1B2C).to_bytes(3, "little")
        return header + payload + b"\x00\x00"
    if kind == "unhandled":     # valid, but nothing the simulator uses
        return mavlink.MAVLink_attitude_message(0, 1.0, 2.0, 3.0, 0, 0, 0).pack(mav)
    if kind == "short":         # length byte promises more than the datagram holds
        return frame[:1] + bytes([255]) + frame[2:]
    raise ValueError(kind)


def payloads(ap: ScriptedAutopilot) -> dict[str, list[bytes]]:
    return {kind: [bytes(m.get_payload()) for m in ap.messages[kind]]
            for kind in ("HIL_SENSOR", "HIL_STATE_QUATERNION")}


def run(sitl_process, port: int, script, hook=None):
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh", "--seed", "3")
    ap = ScriptedAutopilot(port, script)
    try:
        ap.send_heartbeat()
        ap.send_set_message_interval(115, 4000)      # HIL_STATE_QUATERNION every step
        ap.run_until(40_000, wall_timeout_s=30.0)    # link established before any hostility
        ap.before_reply = hook
        ap.run_until(RUN_US, wall_timeout_s=60.0)
    finally:
        ap.close()
    sim.stop()
    return sim, ap


def test_hostile_traffic_leaves_the_run_bit_identical(sitl_process, free_udp_port):
    clean_sim, clean = run(sitl_process, free_udp_port(), wobble_script())
    assert set(clean_sim.summary_counters().values()) == {0}, clean_sim.summary_counters()

    rng = random.Random(1)
    sent = {kind: 0 for kind in JUNK_KINDS}
    intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # a second autopilot
    intruder.bind(("127.0.0.1", 0))
    intruder_mav = mavlink.MAVLink(None, 2, 1)
    intruder_sent = 0

    def hostile(ap: ScriptedAutopilot, t_us: int) -> None:
        nonlocal intruder_sent
        kind = JUNK_KINDS[(t_us // 4000) % len(JUNK_KINDS)]
        ap.send_raw(junk_datagram(kind, ap.mav, rng))        # from the peer's own address
        sent[kind] += 1
        heartbeat = mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(intruder_mav)
        for data in (heartbeat, actuator_frame(intruder_mav, 1.0)):
            intruder.sendto(data, ap.sim_address)
            intruder_sent += 1

    try:
        port = free_udp_port()
        hostile_sim, attacked = run(sitl_process, port, wobble_script(), hostile)
    finally:
        intruder.close()

    a, b = payloads(clean), payloads(attacked)
    for kind in a:
        diffs = [i for i, (x, y) in enumerate(zip(a[kind], b[kind])) if x != y]
        assert len(a[kind]) == len(b[kind]) and not diffs, \
            f"{kind}: {len(a[kind])} vs {len(b[kind])} messages, {len(diffs)} differ"
    counters = hostile_sim.summary_counters()
    expected = {}
    for kind, n in sent.items():
        expected[EXPECTED_COUNTER[kind]] = expected.get(EXPECTED_COUNTER[kind], 0) + n
    for name, n in expected.items():
        assert counters[name] == n, f"{name}: counted {counters[name]}, sent {n}; {counters}"
    assert intruder_sent - 2 <= counters["foreign_peer"] <= intruder_sent, \
        f"foreign_peer {counters['foreign_peer']} of {intruder_sent} intruder datagrams"
    assert counters["peer_takeover"] == 0 and counters["actuator_invalid"] == 0, counters
    assert hostile_sim.find_line("ignoring HIL traffic from") is not None
    # bounded logging: at most one line per category per 5 s of wall time
    warnings = [line for line in hostile_sim.lines if " WARNING: " in line]
    assert len(warnings) <= 3 * len(set(EXPECTED_COUNTER.values()) | {"foreign_peer"}), \
        f"{len(warnings)} warning lines for {sum(sent.values())} bad datagrams"


def nan_script(t_us: int):
    return [math.nan, math.inf, -math.inf, -5.0] + [math.nan] * 12, True


def test_nan_and_out_of_range_actuators_are_clamped(sitl_process, free_udp_port):
    sim, ap = run(sitl_process, free_udp_port(), nan_script)
    states = ap.messages["HIL_STATE_QUATERNION"]
    for s in states:
        norm = math.sqrt(sum(q * q for q in s.attitude_quaternion))
        assert abs(norm - 1.0) < 1e-6, f"attitude quaternion norm {norm} at {s.time_usec}"
    climb = max(s.alt for s in states) / 1000.0 - HOME_ALT_M
    assert climb < 0.06, f"NaN/inf/negative motor commands (read as 0) lifted the vehicle {climb:.3f} m"
    counters = sim.summary_counters()
    # every reply carries 4 invalid motor values (the unused channels are ignored)
    assert counters["actuator_invalid"] >= 4 * (ap.replies - 1), \
        f"actuator_invalid {counters['actuator_invalid']} for {ap.replies} replies"
    assert sim.find_line("clamped 4 invalid actuator value") is not None, sim.text()[-2000:]

    # 1e9 on every motor is clamped to full throttle: bit-identical to a run at exactly 1.0
    # (from 0.1 s on, after lockstep began: a first reply later than its 4 ms freewheel step
    # then only lengthens the idle start and cannot shift the throttle by a step)
    _, clamped = run(sitl_process, free_udp_port(), throttle_script(1e9, armed=True, start_us=100_000))
    _, full = run(sitl_process, free_udp_port(), throttle_script(1.0, armed=True, start_us=100_000))
    assert payloads(clamped) == payloads(full), "clamped 1e9 throttle differs from throttle 1.0"
    climb = full.messages["HIL_STATE_QUATERNION"][-1].alt / 1000.0 - HOME_ALT_M
    assert climb > 5.0, f"full throttle climbed only {climb:.2f} m in 1.9 s"
