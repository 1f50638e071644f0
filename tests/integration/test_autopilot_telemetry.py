"""`autopilot run` telemetry over Zenoh: status at 10 Hz and estimate at 50 Hz of simulation time
(driven by a scripted simulator, so sim time is exact), and a dead Zenoh endpoint never stalls
the lockstep loop."""
from __future__ import annotations

import json
import threading
import time

import zenoh

from contract import autopilot_keys as keys
from autopilot_process import Processes, free_port, mavlink_port_args
from contract.hil_timing import SENSOR_PERIOD_US
from scripted_sim import REPLY_TIMEOUT_S, ScriptedSim
from zenoh_waits import wait_for_remote_subscriber, wait_until

STEPS = 1000            # 4 s of sim time
LINK_WAIT_S = 10.0      # wall: the autopilot's session linking to the test's
DELIVERY_WAIT_S = 5.0   # wall: the last sample of the run reaching the test


def _listening_session(port: int):
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    return zenoh.open(config)


def wait_for_link(session, instance: int = 0) -> None:
    """Until the autopilot's session and the test's exchange declarations (its mavlink/{i}/in
    subscriber is known here), so the test's subscribers are known there."""
    wait_for_remote_subscriber(session, keys.mavlink_in_key(instance), LINK_WAIT_S)


def wait_for_last(samples, interval_us: int, what: str) -> None:
    """Until the sample of the run's last interval (STEPS sensor periods) has arrived; samples()
    returns what was received so far, each with its time_usec."""
    end_us = STEPS * SENSOR_PERIOD_US
    wait_until(lambda: any(p["time_usec"] > end_us - interval_us for p in samples()), DELIVERY_WAIT_S,
               f"the last {what} sample (after {end_us - interval_us} us)", lambda: f"({len(samples())} received)")


def _step(sim: ScriptedSim, k: int) -> None:
    sim.send(sim.sensor(k * SENSOR_PERIOD_US))
    if k % 25 == 0:
        sim.send(sim.gps(k * SENSOR_PERIOD_US))
    sim.wait_for("HIL_ACTUATOR_CONTROLS", REPLY_TIMEOUT_S)


def test_status_and_estimate_rates_in_sim_time_and_payloads():
    zport = free_port(kind=__import__("socket").SOCK_STREAM)
    session = _listening_session(zport)
    received = {"status": [], "estimate": []}
    lock = threading.Lock()

    def on_hand(kind):
        with lock:
            return list(received[kind])

    def on(kind):
        def handler(sample):
            with lock:
                received[kind].append(json.loads(bytes(sample.payload.to_bytes()).decode()))
        return handler

    subs = [session.declare_subscriber(keys.status_key(0), on("status")),
            session.declare_subscriber(keys.estimate_key(0), on("estimate"))]
    sim = ScriptedSim()
    try:
        with Processes() as procs:
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--zenoh-connect",
                                 f"tcp/127.0.0.1:{zport}", *mavlink_port_args())
            sim.wait_for("HEARTBEAT", 20.0)
            ap.wait_for_line(r"zenoh telemetry on autopilot/0", 20.0)
            wait_for_link(session)
            for k in range(1, STEPS + 1):
                _step(sim, k)
            wait_for_last(lambda: on_hand("status"), 100_000, "status")
            wait_for_last(lambda: on_hand("estimate"), 20_000, "estimate")
            assert ap.stop() == 0
    finally:
        sim.close()
        for s in subs:
            s.undeclare()
        session.close()
    status, estimate = received["status"], received["estimate"]
    sim_s = STEPS * SENSOR_PERIOD_US / 1e6
    assert abs(len(status) - sim_s * 10) <= 2, f"{len(status)} status in {sim_s} s of sim time, want ~{sim_s * 10:.0f}"
    assert abs(len(estimate) - sim_s * 50) <= 3, f"{len(estimate)} estimates in {sim_s} s, want ~{sim_s * 50:.0f}"
    gaps = {b["time_usec"] - a["time_usec"] for a, b in zip(status, status[1:])}
    assert gaps <= {100_000, 96_000, 104_000, 120_000}, f"status spacing in sim time: {sorted(gaps)}"
    seqs = [s["seq"] for s in status]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), "status seq must count up by one"
    last = status[-1]
    for field in ("armed", "mode", "main_mode", "sub_mode", "landed_state", "checks", "failsafe", "home"):
        assert field in last, f"status lacks {field}: {last}"
    assert last["mode"] == "AUTO.LOITER" and last["armed"] is False and last["landed_state"] == 1, last
    assert [c["name"] for c in last["checks"]][:4] == ["gyro", "accel", "mag", "baro"], last["checks"]
    battery = last["battery"]
    assert 3.0 < battery["voltage_v"] < 60.0 and 0.95 <= battery["remaining"] <= 1.0, f"battery at rest: {battery}"
    e = estimate[-1]
    assert len(e["pos_ned_m"]) == 3 and len(e["vel_ned_m_s"]) == 3 and len(e["q_wxyz"]) == 4, e
    assert set(e["flags"]) >= {"attitude_ok", "position_ok"}, e["flags"]
    assert abs(sum(q * q for q in e["q_wxyz"]) - 1.0) < 1e-6, e["q_wxyz"]


def test_unreachable_zenoh_endpoint_never_stalls_the_loop():
    dead = free_port(kind=__import__("socket").SOCK_STREAM)   # nobody listens there
    sim = ScriptedSim()
    try:
        with Processes() as procs:
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--zenoh-connect",
                                 f"tcp/127.0.0.1:{dead}", *mavlink_port_args())
            sim.wait_for("HEARTBEAT", 20.0)
            _step(sim, 1)                                  # first reply may wait for compilation
            t0 = time.perf_counter()
            for k in range(2, 501):
                _step(sim, k)
            per_step_ms = (time.perf_counter() - t0) / 499 * 1e3
            assert per_step_ms < 5.0, f"{per_step_ms:.2f} ms per step with a dead Zenoh endpoint"
            assert ap.stop() == 0
            assert ap.summary_value("iterations") == 500, ap.text()
    finally:
        sim.close()
