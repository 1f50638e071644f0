"""`autopilot run` against a scripted simulator on loopback UDP: the HEARTBEAT that starts the
stream, one HIL_ACTUATOR_CONTROLS per HIL_SENSOR, repeats answered without stepping, no ground
truth request unless asked, bad input survived."""
from __future__ import annotations

import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot_process import Processes, mavlink_port_args
from scripted_sim import REPLY_TIMEOUT_S, ScriptedSim

from contract.hil_timing import SENSOR_PERIOD_US  # noqa: E402


@pytest.fixture
def sim():
    s = ScriptedSim()
    yield s
    s.close()


def test_heartbeats_then_one_actuator_reply_per_sensor(sim):
    with Processes() as procs:
        ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--no-zenoh", *mavlink_port_args())
        first = sim.wait_for("HEARTBEAT", 20.0)
        t_first = time.monotonic()
        assert first.autopilot == mavlink.MAV_AUTOPILOT_PX4 and first.base_mode & 128 == 0, first
        second = sim.wait_for("HEARTBEAT", 3.0)
        period_s = time.monotonic() - t_first
        assert 0.7 < period_s < 1.5, f"heartbeats {period_s:.2f} s apart before sensors flow, want ~1 s"
        assert second.get_srcSystem() == 1

        n_steps, replies, others = 600, 0, []
        t0 = time.perf_counter()
        for k in range(1, n_steps + 1):
            t_us = k * SENSOR_PERIOD_US
            sim.send(sim.sensor(t_us))
            if k % 25 == 0:
                sim.send(sim.gps(t_us))
            reply = None
            deadline = time.monotonic() + REPLY_TIMEOUT_S
            while reply is None and time.monotonic() < deadline:
                for msg in sim.recv(deadline - time.monotonic()):
                    if msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                        assert reply is None, f"two replies to the HIL_SENSOR of t={t_us}"
                        reply = msg
                    else:
                        others.append(msg.get_type())
            assert reply is not None, f"no HIL_ACTUATOR_CONTROLS for the HIL_SENSOR of t={t_us}:\n{ap.text()}"
            assert reply.time_usec == t_us, f"reply stamped {reply.time_usec} for the sensor of {t_us}"
            assert reply.flags & 1 == 1 and reply.mode == 1, (reply.flags, reply.mode)
            replies += 1
        round_trip_us = (time.perf_counter() - t0) / n_steps * 1e6
        extra = sim.recv(0.3)
        assert replies == n_steps and not extra, f"{replies} replies for {n_steps} sensors, then {extra}"
        assert "COMMAND_LONG" not in others, f"ground truth requested without --use-ground-truth: {others}"
        assert "HEARTBEAT" not in others[5:], f"heartbeats while sensors flow (PX4 sends none): {others}"
        print(f"round trip per HIL_SENSOR {round_trip_us:.0f} us over {n_steps} steps")

        # the simulator re-sends a pending sensor while paused: same reply, no step
        last_sensor = sim.sensor(n_steps * SENSOR_PERIOD_US)
        sim.send(last_sensor)
        repeat = sim.wait_for("HIL_ACTUATOR_CONTROLS", REPLY_TIMEOUT_S)
        assert repeat.time_usec == n_steps * SENSOR_PERIOD_US
        assert ap.stop() == 0
        assert ap.summary_value("iterations") == n_steps, ap.text()
        assert ap.summary_value("repeats") == 1, ap.text()


def test_ground_truth_requested_with_the_flag_or_refused_with_a_reason(sim):
    with Processes() as procs:
        ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--no-zenoh", "--use-ground-truth",
                             *mavlink_port_args())
        deadline = time.monotonic() + 20.0
        got = None
        while time.monotonic() < deadline and got is None and ap.proc.poll() is None:
            for msg in sim.recv(0.2):
                if msg.get_type() == "COMMAND_LONG":
                    got = msg
        if got is not None:
            assert got.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL and got.param1 == 115, got
            assert got.param2 == 4000.0, f"interval {got.param2} us, want one per HIL_SENSOR"
        else:   # no ground-truth input in this flight core: a clear usage error, exit 2
            ap.proc.wait(20.0)
            assert ap.proc.returncode == 2, ap.text()
            assert "--use-ground-truth" in ap.text(), ap.text()


def test_garbage_and_foreign_messages_do_not_stop_the_loop(sim):
    with Processes() as procs:
        ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--no-zenoh", *mavlink_port_args())
        sim.wait_for("HEARTBEAT", 20.0)
        sim.send(b"\xfd\x10garbage-not-mavlink" * 3)
        sim.send(sim.mav.param_request_list_encode(1, 1).pack(sim.mav))
        for k in range(1, 51):
            sim.send(sim.sensor(k * SENSOR_PERIOD_US))
            reply = sim.wait_for("HIL_ACTUATOR_CONTROLS", REPLY_TIMEOUT_S)
            assert reply.time_usec == k * SENSOR_PERIOD_US
        assert ap.stop() == 0
        assert ap.summary_value("iterations") == 50, ap.text()
