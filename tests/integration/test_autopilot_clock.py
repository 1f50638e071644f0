"""The autopilot's MAVLink clock is simulation time: `autopilot run` started first and left
waiting for the simulator (heartbeats on wall time, time_boot_ms 0), then `sitl run --speed 0`;
every time_boot_ms the ground station sees is the simulation time of the HIL_SENSOR behind it,
so when the simulator stops, the last ATTITUDE / SYSTEM_TIME equal the simulator's final time."""
from __future__ import annotations

import re
import socket
import time

from pymavlink.dialects.v20 import common as mavlink

from autopilot_process import Processes, free_port

STARTUP_WAIT_S = 2.5        # wall: the autopilot waits this long for the simulator
FLIGHT_WALL_S = 3.0         # wall: lockstep at --speed 0 (tens of simulated seconds)
SENSOR_PERIOD_MS = 4        # one HIL_SENSOR step (250 Hz)


class TimeListener:
    """The GCS port: records (wall, type, time_boot_ms) of HEARTBEAT, ATTITUDE and SYSTEM_TIME."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.records: list[tuple[float, str, int]] = []

    def pump(self, duration_s: float) -> None:
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            try:
                data = self.sock.recv(65536)
            except OSError:
                continue
            for msg in self.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "HEARTBEAT":
                    self.records.append((time.monotonic(), kind, -1))
                elif kind in ("ATTITUDE", "SYSTEM_TIME"):
                    self.records.append((time.monotonic(), kind, int(msg.time_boot_ms)))

    def times(self, kind: str, since_wall: float = -1.0) -> list[int]:
        return [t for wall, k, t in self.records if k == kind and wall >= since_wall]

    def close(self) -> None:
        self.sock.close()


def test_time_boot_ms_is_simulation_time_after_a_startup_wait():
    hil, gcs_port = free_port(), free_port()
    listener = TimeListener(gcs_port)
    try:
        with Processes() as procs:
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{hil}", "--no-zenoh", "--gcs-remote-port", str(gcs_port),
                                 "--gcs-bind-port", str(free_port()), "--api-remote-port", str(free_port()),
                                 "--api-bind-port", str(free_port()))
            ap.wait_for_line(r"autopilot ready:", 60.0)
            listener.pump(STARTUP_WAIT_S)
            beats = len(listener.times("HEARTBEAT"))
            waiting_times = listener.times("SYSTEM_TIME") + listener.times("ATTITUDE")
            assert beats >= 2, f"{beats} GCS heartbeats in {STARTUP_WAIT_S} s before the simulator started"
            assert waiting_times and set(waiting_times) == {0}, \
                f"time_boot_ms before the first HIL_SENSOR: {sorted(set(waiting_times))[:5]} (want 0)"

            sim = procs.sitl("--speed", "0", "--no-zenoh", "--hil-port", str(hil))
            ap.wait_for_line(r"sensors flowing", 20.0)
            listener.pump(FLIGHT_WALL_S)
            assert sim.stop() == 0, sim.text()
            stopped_wall = time.monotonic()
            summary = next(line for line in sim.lines if "sitl stopped:" in line)
            match = re.search(r"sim t=([0-9.]+) s steps=(\d+)", summary)
            assert match, summary
            sim_end_ms = round(float(match.group(1)) * 1000.0)
            listener.pump(1.5)                       # the autopilot keeps streaming on wall time
            assert ap.stop() == 0, ap.text()
            ap_time_s = float(re.search(r"sim_t=([0-9.]+) s", _summary(ap)).group(1))
    finally:
        listener.close()

    attitude = listener.times("ATTITUDE")
    assert all(b >= a for a, b in zip(attitude, attitude[1:])), "ATTITUDE.time_boot_ms ran backwards"
    after = listener.times("ATTITUDE", stopped_wall + 0.3) + listener.times("SYSTEM_TIME", stopped_wall + 0.3)
    assert after, "no ATTITUDE / SYSTEM_TIME after the simulator stopped (streams must continue)"
    assert sim_end_ms > 5000, f"the simulation ran only {sim_end_ms} ms"
    # the simulator's clock stands one step past the last HIL_SENSOR it sent, or on it
    worst = max(abs(t - sim_end_ms) for t in after)
    assert worst <= SENSOR_PERIOD_MS, (f"time_boot_ms after the stop {sorted(set(after))} vs the simulator's "
                                       f"final time {sim_end_ms} ms (startup wait {STARTUP_WAIT_S} s)")
    assert abs(ap_time_s * 1000.0 - max(after)) <= 1.0, \
        f"autopilot's own clock {ap_time_s:.3f} s, its last time_boot_ms {max(after)} ms"
    print(f"simulation ended at {sim_end_ms} ms; time_boot_ms after it {sorted(set(after))}; "
          f"{len(attitude)} ATTITUDE messages, non-decreasing")


def _summary(ap) -> str:
    return next(line for line in ap.lines if "autopilot stopped:" in line)
