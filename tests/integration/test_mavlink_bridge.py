"""`sitl bridge`: a ground station that reaches the vehicles only through Zenoh flies one of two
vehicles (arm, take off, land, auto-disarm) with the project's own GCS script; ground truth shows
the flown vehicle climbed and the other stayed on the ground; garbage sent to the bridge is
counted and survived."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from contract import sitl_keys
from fleet.stack import Stack
from fleet.truth_recorder import PositionRecorder
from stack_support import fast_stack_config

REPO = Path(__file__).resolve().parents[2]
ALT_M = 5.0
FLIGHT_WALL_S = 180.0


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _start_bridge(router: str, gcs_port: int) -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-m", "fleet", "bridge", "--zenoh-connect", router,
                             "--udp", f"127.0.0.1:{gcs_port}"], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60.0
    for line in proc.stdout:
        print("bridge:", line.rstrip())
        if "ready: UDP" in line:
            return proc, int(line.split("ready: UDP ", 1)[1].split()[0].rsplit(":", 1)[1])
        if time.monotonic() > deadline:
            break
    proc.kill()
    raise AssertionError("sitl bridge printed no ready line")


def _stop(proc: subprocess.Popen) -> tuple[int, str]:
    proc.send_signal(signal.SIGINT)
    rest, _ = proc.communicate(timeout=20)
    print(rest)
    return proc.returncode, rest


@pytest.mark.timeout(400)
def test_fly_one_of_two_vehicles_through_the_bridge(tmp_path, port_slot):
    config = fast_stack_config(port_slot, tmp_path, vehicles=2)
    gcs_port = _free_udp_port()            # only the bridge sends here: the stack's GCS port is another
    with Stack(config, progress=print) as stack:
        flown = PositionRecorder(stack.session, sitl_keys.truth_key(1))
        idle = PositionRecorder(stack.session, sitl_keys.truth_key(0))
        bridge, bridge_port = _start_bridge(config.zenoh_endpoint, gcs_port)
        try:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as junk:
                for garbage in (b"\xfd\xff not mavlink", b"", b"\xfe" * 300):
                    junk.sendto(garbage, ("127.0.0.1", bridge_port))
            done = subprocess.run(
                [sys.executable, "-m", "gcs_scripts.takeoff_hover_land", "--url", f"udpin:127.0.0.1:{gcs_port}",
                 "--sysid", "2", "--alt", f"{ALT_M:g}", "--hover", "2"],
                cwd=REPO, capture_output=True, text=True, timeout=FLIGHT_WALL_S)
            print(done.stdout, done.stderr)
        finally:
            code, tail = _stop(bridge)
        _, pos_flown, _ = flown.arrays()
        _, pos_idle, _ = idle.arrays()
    assert done.returncode == 0, f"flight through the bridge failed:\n{done.stdout}\n{done.stderr}"
    assert "disarmed" in done.stdout, done.stdout
    climb_m = float(np.max(-pos_flown[:, 2]))
    idle_m = float(np.max(np.abs(pos_idle[:, 2])))
    assert abs(climb_m - ALT_M) < 1.0, f"vehicle 2 peaked at {climb_m:.2f} m in truth, commanded {ALT_M} m"
    assert idle_m < 0.2, f"vehicle 1 (not flown) moved {idle_m:.3f} m vertically"
    assert abs(pos_flown[-1, 2]) < 0.2, f"vehicle 2 ended {-pos_flown[-1, 2]:.2f} m up, not landed"
    assert code == 0, f"bridge exit code {code}"
    counters = json.loads(tail.split("stopped; ", 1)[1].splitlines()[0])
    assert counters["vehicles"] == {"1": 0, "2": 1}, counters
    assert counters["bad_datagrams"] >= 2, f"garbage datagrams not counted: {counters}"
    assert counters["to_vehicle_frames"] > 10 and counters["to_gcs_frames"] > 100, counters
