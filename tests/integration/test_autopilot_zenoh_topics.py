"""`autopilot run` over Zenoh: setpoint and actuators at 50 Hz of sim time, events as they happen,
and a whole MAVLink link on mavlink/{i}/out and mavlink/{i}/in (commands in, acks out), with
garbage on mavlink/{i}/in counted and survived. Driven by a scripted simulator (exact sim time)."""
from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import zenoh
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from contract import autopilot_keys as keys
from autopilot_process import Processes, free_port, mavlink_port_args
from test_autopilot_lockstep import REPLY_TIMEOUT_S, SENSOR_PERIOD_US, ScriptedSim
from test_autopilot_telemetry import _listening_session, _step, wait_for_last, wait_for_link

STEPS = 1000                 # 4 s of sim time
GCS_SYSID = 255


class Collector:
    """Every sample of a few keys, decoded (JSON) or raw (MAVLink), with a lock."""

    def __init__(self, session, json_keys: dict[str, str], raw_keys: dict[str, str]) -> None:
        self.lock = threading.Lock()
        self.samples: dict[str, list] = {name: [] for name in (*json_keys, *raw_keys)}
        self.subs = [session.declare_subscriber(k, self._handler(n, True)) for n, k in json_keys.items()]
        self.subs += [session.declare_subscriber(k, self._handler(n, False)) for n, k in raw_keys.items()]

    def _handler(self, name: str, as_json: bool):
        def handler(sample):
            data = bytes(sample.payload.to_bytes())
            with self.lock:
                self.samples[name].append(json.loads(data) if as_json else data)
        return handler

    def get(self, name: str) -> list:
        with self.lock:
            return list(self.samples[name])

    def close(self) -> None:
        for s in self.subs:
            s.undeclare()


def _mavlink_messages(frames: list[bytes]) -> list:
    parser = mavlink.MAVLink(None)
    msgs = []
    for frame in frames:
        msgs.extend(parser.parse_buffer(frame) or [])
    return msgs


def _tlog_messages(path: Path) -> list:
    conn = mavutil.mavlink_connection(str(path))
    msgs = []
    while (msg := conn.recv_match()) is not None:
        msgs.append(msg)
    conn.close()
    return msgs


def _check_tlogs(tlog_dir: Path) -> None:
    """One readable .tlog per link; the Zenoh link's holds the commands received and their acks,
    stamped on the schedule clock (ATTITUDE 15 Hz -> ~66.7 ms apart)."""
    paths = {p.name.split("-")[1]: p for p in tlog_dir.glob("autopilot0-*.tlog")}
    assert sorted(paths) == ["api", "gcs", "zenoh"], f"tlogs: {sorted(p.name for p in tlog_dir.iterdir())}"
    msgs = _tlog_messages(paths["zenoh"])
    types = {m.get_type() for m in msgs}
    assert {"HEARTBEAT", "ATTITUDE", "COMMAND_LONG", "COMMAND_ACK"} <= types, f"zenoh tlog: {sorted(types)}"
    stamps = [m._timestamp for m in msgs if m.get_type() == "ATTITUDE" and m.get_srcSystem() == 1]
    gaps_ms = sorted(1e3 * (b - a) for a, b in zip(stamps, stamps[1:]))
    median_ms = gaps_ms[len(gaps_ms) // 2]
    assert 60.0 <= median_ms <= 75.0, f"ATTITUDE every {median_ms:.1f} ms of tlog time, want ~66.7 (15 Hz)"
    assert abs(stamps[0] - time.time()) < 600, f"tlog time {stamps[0]} is not near the Unix time of this run"
    dump = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "HEARTBEAT",
                           str(paths["gcs"])], capture_output=True, text=True, timeout=60)
    lines = [line for line in dump.stdout.splitlines() if "HEARTBEAT" in line]
    assert dump.returncode == 0 and len(lines) >= 3, f"mavlogdump exit {dump.returncode}: {dump.stdout[-500:]} {dump.stderr[-500:]}"


def test_setpoint_actuators_events_and_mavlink_link_over_zenoh(tmp_path):
    zport = free_port(kind=socket.SOCK_STREAM)
    session = _listening_session(zport)
    collector = Collector(session, {"setpoint": keys.setpoint_key(0), "actuators": keys.actuators_key(0),
                                    "events": keys.events_key(0)},
                          {"out": keys.mavlink_out_key(0)})
    to_vehicle = session.declare_publisher(keys.mavlink_in_key(0))
    gcs = mavlink.MAVLink(None, GCS_SYSID, mavlink.MAV_COMP_ID_MISSIONPLANNER)
    sim = ScriptedSim()
    try:
        with Processes() as procs:
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--zenoh-connect",
                                 f"tcp/127.0.0.1:{zport}", "--tlog-dir", str(tmp_path), *mavlink_port_args())
            sim.wait_for("HEARTBEAT", 20.0)
            ap.wait_for_line(r"zenoh telemetry on autopilot/0", 20.0)
            wait_for_link(session)
            for k in range(1, STEPS + 1):
                _step(sim, k)
                if k == STEPS // 2:
                    to_vehicle.put(b"\xfd\x09garbage, not a frame")            # counted, ignored
                    to_vehicle.put(b"\x00" * 10_000)                            # oversized: dropped
                    to_vehicle.put(gcs.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                        0, 0, 0).pack(gcs))
                    to_vehicle.put(gcs.command_long_encode(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                           1, 0, 0, 0, 0, 0, 0).pack(gcs))
                    to_vehicle.put(gcs.command_long_encode(1, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0).pack(gcs))
            wait_for_last(lambda: collector.get("setpoint"), 20_000, "setpoint")
            wait_for_last(lambda: collector.get("actuators"), 20_000, "actuators")
            assert ap.stop() == 0
            dropped, received = ap.summary_value("mavlink_in_dropped"), ap.summary_value("mavlink_in_received")
            assert dropped == 1 and received >= 4, f"mavlink/0/in: {received} received, {dropped} dropped (the 10 kB put)"
    finally:
        sim.close()
        collector.close()
        to_vehicle.undeclare()
        session.close()
    sim_s = STEPS * SENSOR_PERIOD_US / 1e6
    setpoint, actuators, events = collector.get("setpoint"), collector.get("actuators"), collector.get("events")
    for name, got in (("setpoint", setpoint), ("actuators", actuators)):
        assert abs(len(got) - sim_s * 50) <= 3, f"{len(got)} {name} samples in {sim_s} s of sim time, want ~{sim_s * 50:.0f}"
        seqs = [p["seq"] for p in got]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), f"{name} seq must count up by one"
        gaps = {b["time_usec"] - a["time_usec"] for a, b in zip(got, got[1:])}
        assert gaps <= {20_000, 16_000, 24_000}, f"{name} spacing in sim time: {sorted(gaps)}"
    sp = setpoint[-1]
    assert sp["control_mode"] in ("disarmed", "idle", "flying") and len(sp["q_sp_wxyz"]) == 4, sp
    assert len(sp["pos_sp_ned_m"]) == 3 and len(sp["vel_sp_ned_m_s"]) == 3, sp
    act = actuators[-1]
    assert len(act["controls"]) == 16 and len(act["motor_u"]) == 4, act
    assert set(act["saturated"]) == {"roll_pitch", "yaw", "thrust"}, act
    kinds = [e["kind"] for e in events]
    assert any(k in ("arming", "refusal") for k in kinds), f"no arming/refusal event after the arm command: {events}"
    assert all(e["severity_name"] and e["text"] for e in events), events
    assert [e["seq"] for e in events] == list(range(len(events))), f"event seq not 0.. in order: {events}"
    msgs = _mavlink_messages(collector.get("out"))
    types = {m.get_type() for m in msgs}
    assert {"HEARTBEAT", "ATTITUDE", "SYS_STATUS"} <= types, f"mavlink/0/out carried {sorted(types)}"
    acks = {m.command: m.result for m in msgs if m.get_type() == "COMMAND_ACK"}
    assert mavlink.MAV_CMD_COMPONENT_ARM_DISARM in acks, f"no ARM ack on mavlink/0/out: {acks}"
    assert acks.get(31999) == mavlink.MAV_RESULT_UNSUPPORTED, f"unknown command ack: {acks}"
    assert all(m.get_srcSystem() == 1 for m in msgs), "frames on mavlink/0/out come from system 1"
    hb_rate_hz = sum(m.get_type() == "HEARTBEAT" for m in msgs) / sim_s
    assert 0.5 <= hb_rate_hz <= 2.0, f"HEARTBEAT on mavlink/0/out at {hb_rate_hz:.2f} Hz of sim time, want ~1"
    _check_tlogs(tmp_path)
