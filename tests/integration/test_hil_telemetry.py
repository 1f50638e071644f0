"""Ground truth over Zenoh: sitl/{i}/truth at 50 Hz of sim time, status, and a failing session."""

import json
import math
import threading
import time

import zenoh

from conftest import free_tcp_port_number
from scripted_autopilot import ScriptedAutopilot, throttle_script

TRUTH_INTERVAL_US = 20_000          # 50 Hz of sim time
TRUTH_FIELDS = ("seq", "time_usec", "pos_ned_m", "vel_ned_m_s", "q_wxyz", "omega_frd_rad_s",
                "lat_deg", "lon_deg", "alt_m", "rotor_rad_s", "armed")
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
        time.sleep(0.5)                      # let the subscription reach the new publisher
        ap = ScriptedAutopilot(port, throttle_script(1.0, armed=True, start_us=1_000_000))
        try:
            ap.run_until(2_000_000, wall_timeout_s=30.0)
        finally:
            ap.close()
        time.sleep(0.3)                      # deliveries in flight
        truth = collector.of("sitl/3/truth")
        status = collector.of("sitl/3/status")
    finally:
        subscriber.undeclare()
        router.close()

    assert len(truth) >= 95, f"{len(truth)} truth samples for 2 s of sim time at 50 Hz"
    missing = [f for f in TRUTH_FIELDS if f not in truth[0]]
    assert not missing, f"truth lacks {missing}: {truth[0]}"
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
    assert len(last["rotor_rad_s"]) == 4 and min(last["rotor_rad_s"]) > 500.0, last["rotor_rad_s"]
    assert last["pos_ned_m"][2] < -1.0 and last["vel_ned_m_s"][2] < -1.0, \
        f"full throttle from 1 s: down {last['pos_ned_m'][2]:.2f} m, vd {last['vel_ned_m_s'][2]:.2f} m/s"
    assert status, "no sitl/3/status sample"
    assert status[-1]["phase"] == "lockstep" and set(status[-1]["counters"].values()) == {0}, status[-1]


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
