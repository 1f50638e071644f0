"""`autopilot run` with the real `sitl run`: lockstep counts, HIL link loss and return (the GCS
link keeps its heartbeats meanwhile), TCP client mode with the simulator started later."""
from __future__ import annotations

import socket
import time

from pymavlink.dialects.v20 import common as mavlink

from autopilot_process import Processes, free_port

LOSS_DETECT_S = 5.0   # wall: --hil-timeout 1 s plus process scheduling on a loaded machine


def _mavlink_ports():
    gcs_remote = free_port()
    args = ["--gcs-remote-port", str(gcs_remote), "--gcs-bind-port", str(free_port()),
            "--api-remote-port", str(free_port()), "--api-bind-port", str(free_port())]
    return gcs_remote, args


class GcsListener:
    """Receives what the autopilot's GCS link sends to its remote port."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True

    def heartbeats(self, duration_s: float) -> list[float]:
        """Wall times of the HEARTBEATs received over duration_s."""
        out = []
        deadline = time.monotonic() + duration_s
        while (remaining := deadline - time.monotonic()) > 0:
            self.sock.settimeout(remaining)
            try:
                data, _ = self.sock.recvfrom(65536)
            except socket.timeout:
                break
            for msg in self.parser.parse_buffer(data) or []:
                if msg.get_type() == "HEARTBEAT":
                    out.append(time.monotonic())
        return out

    def close(self) -> None:
        self.sock.close()


def test_lockstep_one_reply_per_step_with_the_real_simulator():
    hil = free_port()
    gcs_remote, ports = _mavlink_ports()
    with Processes() as procs:
        sim = procs.sitl("--speed", "0", "--no-zenoh", "--hil-port", str(hil))
        ap = procs.autopilot("--hil", f"udp:127.0.0.1:{hil}", "--no-zenoh", *ports)
        sim.wait_for_line(r"first actuator message .*: lockstep", 30.0)
        time.sleep(3.0)
        sim.stop()                    # the simulator first: it must never have waited 1 s for a reply
        assert ap.stop() == 0
        summary = sim.wait_for_line(r"sitl stopped:", 5.0)
        steps = int(summary.split("steps=")[1].split()[0])
        iterations = ap.summary_value("iterations")
        # every lockstep step waited for exactly one reply; the sim freewheels 1-3 steps before
        # the first one and may stop between sending a sensor and reading its reply
        assert steps > 1000, f"only {steps} steps in 3 s unthrottled:\n{sim.text()}"
        assert abs(iterations - steps) <= 3, f"autopilot iterations {iterations} vs sim steps {steps}"
        assert " pause=0 " in summary, f"the simulator paused on a silent autopilot: {summary}"


def test_hil_loss_keeps_gcs_heartbeats_and_the_restarted_sim_continues():
    hil = free_port()
    gcs_remote, ports = _mavlink_ports()
    gcs = GcsListener(gcs_remote)
    try:
        with Processes() as procs:
            sim = procs.sitl("--speed", "0", "--no-zenoh", "--hil-port", str(hil))
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{hil}", "--no-zenoh", "--hil-timeout", "1", *ports)
            ap.wait_for_line(r"sensors flowing", 30.0)
            sim.wait_for_line(r"lockstep", 30.0)
            time.sleep(1.0)
            sim.kill()                                   # the simulator dies without a word
            lost = ap.wait_for_line(r"HIL link lost", LOSS_DETECT_S)
            assert "no HIL_SENSOR for" in lost, lost
            beats = gcs.heartbeats(3.5)
            assert len(beats) >= 3, f"{len(beats)} GCS heartbeats in 3.5 s while the HIL link was down"
            assert ap.count(r"HIL link lost") == 1, "the loss is logged once"

            mark = ap.line_count
            sim2 = procs.sitl("--speed", "0", "--no-zenoh", "--hil-port", str(hil))
            back = ap.wait_for_line(r"HIL link back", 15.0, after=mark)
            assert "after" in back, back
            ap.wait_for_line(r"simulation time jumped", 5.0, after=mark)  # the new sim starts at t=0
            sim2.wait_for_line(r"first actuator message .*: lockstep", 15.0)
            time.sleep(1.5)
            assert ap.stop() == 0
            sim2.stop()
            steps2 = int(sim2.wait_for_line(r"sitl stopped:", 5.0).split("steps=")[1].split()[0])
            assert steps2 > 250, f"the restarted simulator ran only {steps2} steps:\n{ap.text()}"
            assert ap.summary_value("hil_losses") == 1 and ap.summary_value("time_jumps") == 1, ap.text()
    finally:
        gcs.close()


def test_tcp_client_waits_for_the_simulator_then_flies_lockstep():
    hil = free_port(socket.SOCK_STREAM)
    gcs_remote, ports = _mavlink_ports()
    with Processes() as procs:
        ap = procs.autopilot("--hil", f"tcp:127.0.0.1:{hil}", "--no-zenoh", *ports)
        waiting = ap.wait_for_line(r"waiting for the simulator at tcp:127\.0\.0\.1", 20.0)
        assert "retrying" in waiting, waiting
        time.sleep(1.2)
        assert ap.count(r"waiting for the simulator") == 1, "the wait is logged once, not per retry"
        sim = procs.sitl("--speed", "0", "--no-zenoh", "--tcp", "--hil-port", str(hil))
        ap.wait_for_line(r"connected to the simulator at tcp:", 10.0)
        sim.wait_for_line(r"first actuator message .*: lockstep", 20.0)
        time.sleep(2.0)
        assert ap.stop() == 0
        time.sleep(0.2)
        sim.stop()
        steps = int(sim.wait_for_line(r"sitl stopped:", 5.0).split("steps=")[1].split()[0])
        iterations = ap.summary_value("iterations")
        assert steps > 500 and abs(iterations - steps) <= 3, \
            f"sim steps {steps}, autopilot iterations {iterations}\n{sim.text()}\n{ap.text()}"
