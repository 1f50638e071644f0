"""Ground truth over Zenoh: sitl/{i}/truth at 50 Hz of sim time (through a router and straight
from a standalone simulator's documented endpoint), status, a failing session, clean stops."""

import json
import math
import random
import signal
import socket
import threading
import time

import pytest
import zenoh

from conftest import free_tcp_port_number
from scripted_autopilot import ScriptedAutopilot, throttle_script
from zenoh_waits import wait_for_remote_subscriber, wait_until

TRUTH_INTERVAL_US = 20_000          # 50 Hz of sim time
# docs/telemetry.md, sitl/{i}/truth: field -> (type, length of a list or None); 4 rotors, no servo
TRUTH_FIELDS = {
    "seq": (int, None), "time_usec": (int, None), "pos_ned_m": (list, 3),
    "vel_ned_m_s": (list, 3), "q_wxyz": (list, 4), "omega_frd_rad_s": (list, 3),
    "specific_force_frd_m_s2": (list, 3), "lat_deg": (float, None), "lon_deg": (float, None),
    "alt_m": (float, None), "rotor_rad_s": (list, 4), "servo_rad": (list, 0),
    "wind_ned_m_s": (list, 3), "on_ground": (bool, None), "armed": (bool, None),
}
DELIVERY_WAIT_S = 5.0               # wall: the last sample of a run reaching the subscriber
STANDALONE_BASE_PORT = 7450          # docs/hil.md: a standalone sitl i listens on 7450 + i
HOME_LAT_DEG, HOME_LON_DEG, HOME_ALT_M = 47.397742, 8.545594, 488.0   # PX4 SITL default home


def open_router(port: int):
    config = zenoh.Config()
    config.insert_json5("mode", '"router"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    return zenoh.open(config)


class Collector:
    def __init__(self):
        self.lock = threading.Lock()
        self.samples: list[tuple[str, dict]] = []

    def __call__(self, sample) -> None:
        with self.lock:
            self.samples.append((str(sample.key_expr), json.loads(sample.payload.to_bytes())))

    def of(self, key: str) -> list[dict]:
        with self.lock:
            return [payload for k, payload in self.samples if k == key]

    def wait_for_truth_until(self, key: str, end_us: int) -> None:
        """Until the last truth sample due before sim time end_us (50 Hz) has arrived."""
        wait_until(lambda: any(t["time_usec"] > end_us - TRUTH_INTERVAL_US for t in self.of(key)),
                   DELIVERY_WAIT_S, f"the {key} sample of the last 20 ms before {end_us} us",
                   lambda: f"({len(self.of(key))} samples)")


def test_truth_published_at_50_hz_of_sim_time(sitl_process, free_udp_port):
    zenoh_port = free_tcp_port_number()
    router = open_router(zenoh_port)
    collector = Collector()
    subscriber = router.declare_subscriber("sitl/**", collector)
    try:
        port = free_udp_port()
        sim = sitl_process("--hil-port", str(port), "--speed", "0", "--instance", "3",
                           "--zenoh-connect", f"tcp/127.0.0.1:{zenoh_port}")
        sim.wait_for_line("zenoh telemetry on sitl/3/truth", timeout_s=10.0)
        wait_for_remote_subscriber(router, "sitl/3/reset")   # linked: our subscription reaches the sim
        ap = ScriptedAutopilot(port, throttle_script(1.0, armed=True, start_us=1_000_000))
        try:
            end_us = ap.run_until(2_000_000, wall_timeout_s=30.0)
        finally:
            ap.close()
        collector.wait_for_truth_until("sitl/3/truth", end_us)   # the last status (1 Hz) went before
        truth = collector.of("sitl/3/truth")
        status = collector.of("sitl/3/status")
    finally:
        subscriber.undeclare()
        router.close()

    check_truth_stream(truth)
    assert status, "no sitl/3/status sample"
    assert status[-1]["phase"] == "lockstep" and set(status[-1]["counters"].values()) == {0}, status[-1]


def check_truth_stream(truth: list[dict]) -> None:
    """2 s of sim time, full throttle armed from 1 s: 50 Hz of sim time, every documented field."""
    assert len(truth) >= 95, f"{len(truth)} truth samples for 2 s of sim time at 50 Hz"
    for t in truth:
        bad = {f: t.get(f) for f, (kind, length) in TRUTH_FIELDS.items()
               if type(t.get(f)) is not kind or (length is not None and len(t[f]) != length)}
        assert not bad, f"fields missing or of the wrong type/length {bad} in {t}"
        assert not set(t) - set(TRUTH_FIELDS), f"undocumented fields {set(t) - set(TRUTH_FIELDS)}"
    seqs = [t["seq"] for t in truth]
    steps = {b["time_usec"] - a["time_usec"] for a, b in zip(truth, truth[1:])}
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), f"seq not consecutive: {seqs[:10]}..."
    assert steps == {TRUTH_INTERVAL_US}, f"truth time steps {steps} us"
    for t in truth:
        assert abs(math.sqrt(sum(q * q for q in t["q_wxyz"])) - 1.0) < 1e-9, t
        assert t["armed"] == (t["time_usec"] >= 1_004_000), f"armed {t['armed']} at {t['time_usec']}"
    first, last = truth[0], truth[-1]
    assert abs(first["lat_deg"] - HOME_LAT_DEG) < 1e-7 and abs(first["lon_deg"] - HOME_LON_DEG) < 1e-7
    assert abs(first["alt_m"] - (HOME_ALT_M - first["pos_ned_m"][2])) < 1e-9, first
    assert first["on_ground"] and abs(first["specific_force_frd_m_s2"][2] + 9.80665) < 1e-3, first
    assert len(last["rotor_rad_s"]) == 4 and min(last["rotor_rad_s"]) > 500.0, last["rotor_rad_s"]
    assert last["pos_ned_m"][2] < -1.0 and last["vel_ned_m_s"][2] < -1.0, \
        f"full throttle from 1 s: down {last['pos_ned_m'][2]:.2f} m, vd {last['vel_ned_m_s'][2]:.2f} m/s"
    assert not last["on_ground"] and last["specific_force_frd_m_s2"][2] < -12.0, last


def free_standalone_instance() -> int:
    """An instance whose documented Zenoh port 7450 + i is free on loopback just now."""
    rng = random.Random()
    for _ in range(50):
        instance = rng.randrange(100, 1000)
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            try:
                probe.bind(("127.0.0.1", STANDALONE_BASE_PORT + instance))
            except OSError:
                continue
        return instance
    raise AssertionError("no free port in 7550..8449 for a standalone sitl instance")


def test_standalone_truth_on_the_documented_endpoint(sitl_process, free_udp_port):
    """No --zenoh-connect: a subscriber that knows only the instance number connects to
    tcp/127.0.0.1:7450+i and receives sitl/i/truth."""
    instance = free_standalone_instance()
    port = free_udp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--instance", str(instance))
    endpoint = f"tcp/127.0.0.1:{STANDALONE_BASE_PORT + instance}"
    assert sim.find_line(f"sitl ready: instance {instance}.*zenoh listening on {endpoint}"), sim.text()
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    subscriber_session = zenoh.open(config)
    collector = Collector()
    subscriber = subscriber_session.declare_subscriber(f"sitl/{instance}/truth", collector)
    try:
        wait_for_remote_subscriber(subscriber_session, f"sitl/{instance}/reset")   # linked to the sim
        ap = ScriptedAutopilot(port, throttle_script(1.0, armed=True, start_us=1_000_000))
        try:
            end_us = ap.run_until(2_000_000, wall_timeout_s=30.0)
        finally:
            ap.close()
        collector.wait_for_truth_until(f"sitl/{instance}/truth", end_us)
        truth = collector.of(f"sitl/{instance}/truth")
    finally:
        subscriber.undeclare()
        subscriber_session.close()
    check_truth_stream(truth)
    assert sim.stop() == 0


@pytest.mark.parametrize("delay_s", [0.0, 0.25, 0.5])
def test_sigterm_at_once_with_a_dead_router_exits_cleanly(sitl_process, free_udp_port, delay_s):
    """--zenoh-connect to an endpoint nobody listens on, SIGTERM right after start: exit 0 with
    the summary line, no abort ("FATAL: exception not rethrown", exit -6, when a Python thread
    was still inside zenoh.open at exit). The session opens before the ready line (no thread)."""
    dead_endpoint = f"tcp/127.0.0.1:{free_tcp_port_number()}"
    sim = sitl_process("--hil-port", str(free_udp_port()), "--zenoh-connect", dead_endpoint)
    opened = [i for i, line in enumerate(sim.lines) if "zenoh telemetry on sitl/0/truth" in line]
    ready = [i for i, line in enumerate(sim.lines) if "sitl ready:" in line]
    assert opened and ready and opened[0] < ready[0], \
        f"the session must be open before the ready line:\n{sim.text()}"
    time.sleep(delay_s)
    status = sim.stop(signal.SIGTERM)
    text = sim.text()
    assert status == 0 and "FATAL" not in text and "not rethrown" not in text, \
        f"exit status {status} after SIGTERM {delay_s} s after start:\n{text[-3000:]}"
    assert sim.find_line(r"sitl stopped: .*\(on SIGTERM\)"), text[-3000:]


def test_failing_zenoh_session_disables_telemetry_only(sitl_process, free_udp_port):
    port = free_udp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--zenoh-connect", "bogus/endpoint")
    line = sim.wait_for_line("zenoh telemetry disabled", timeout_s=10.0)
    assert "cannot open the Zenoh session" in line, line
    ap = ScriptedAutopilot(port)
    try:
        assert ap.run_until(1_000_000, wall_timeout_s=30.0) == 1_000_000
    finally:
        ap.close()
    assert sim.stop() == 0
    assert len([l for l in sim.lines if "zenoh" in l.lower() and "ERROR" in l]) == 1, sim.text()


def test_reset_over_zenoh_sets_bit_31_once_and_rests_the_vehicle(sitl_process, free_udp_port):
    zenoh_port = free_tcp_port_number()
    router = open_router(zenoh_port)
    try:
        port = free_udp_port()
        sim = sitl_process("--hil-port", str(port), "--speed", "0", "--instance", "2",
                           "--zenoh-connect", f"tcp/127.0.0.1:{zenoh_port}")
        sim.wait_for_line("zenoh telemetry on sitl/2/truth", timeout_s=10.0)
        wait_for_remote_subscriber(router, "sitl/2/reset")
        ap = ScriptedAutopilot(port, throttle_script(1.0, armed=True))
        try:
            ap.send_heartbeat()
            ap.send_set_message_interval(115, 4000)       # HIL_STATE_QUATERNION every step
            reset_at_us = ap.run_until(1_500_000, wall_timeout_s=30.0)   # climbing, step pending
            router.put("sitl/2/reset", b"")
            # delivered while the sim waits for the reply: the sim takes the request only between
            # steps, and nothing outside it shows that the flag is set, so this one is a fixed wait
            time.sleep(0.3)
            ap.run_until(reset_at_us + 200_000, wall_timeout_s=30.0)
        finally:
            ap.close()
    finally:
        router.close()
    sim.wait_for_line(f"simulation reset at sim t={(reset_at_us + 4000) / 1e6:.6f} s", timeout_s=2.0)
    flagged = [m.time_usec for m in ap.messages["HIL_SENSOR"] if m.fields_updated & (1 << 31)]
    assert flagged == [reset_at_us + 4000], f"bit 31 on HIL_SENSOR at {flagged}, reset after {reset_at_us}"
    times = [m.time_usec for m in ap.messages["HIL_SENSOR"]]
    assert all(b - a == 4000 for a, b in zip(times, times[1:])), "sim time must run on through a reset"
    states = {m.time_usec: m for m in ap.messages["HIL_STATE_QUATERNION"]}
    before, after = states[reset_at_us], states[reset_at_us + 4000]
    assert before.alt / 1000.0 - HOME_ALT_M > 3.0, f"not climbing before the reset: {before.alt} mm"
    assert abs(after.alt / 1000.0 - HOME_ALT_M) < 0.06 and after.vz == 0, \
        f"after the reset: alt {after.alt} mm, vz {after.vz} cm/s"
