"""The compose services' commands (docker/compose.yaml) run here for real, without a container
engine: a Zenoh router opened by the test stands in for zenohd, then the `stack` service's
`sitl up ... --zenoh-connect` joins it, the `monitor` service's command (with `--once --json`)
and the `recorder` service's (with `--duration`) read it, and SIGINT stops the stack cleanly.

What changes from the compose file: the router endpoint (a free loopback port instead of 7447),
`--port-offset` of the test's port slot (tests/integration/stack_support.py), SPEED=0 through compose's own
`${SPEED:-1}`, logs and the recording under tmp_path. The processes start in tmp_path, like the
image's WORKDIR /data, so they import the installed package.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from stack_support import alive, command_line, descendants, port_offset, read_until_ready
from fleet.zenoh_router import free_tcp_endpoint, open_router

REPO = Path(__file__).resolve().parents[2]
COMPOSE = REPO / "docker" / "compose.yaml"
READY_WALL_S = 120.0    # the first start compiles the numba kernels (sitl up's own ready wait)
STOP_WALL_S = 20.0      # compose's stop_grace_period for the stack
GONE_WALL_S = 5.0       # children gone after the launcher exited
TOOL_WALL_S = 60.0      # bound on one monitor / recorder run
RECORD_S = 3.0          # wall seconds the recorder records
MIN_TRUTH_HZ = 10.0     # sitl/0/truth is 50 Hz of sim time; at --speed 0 faster in wall time
VARIABLE = re.compile(r"\$\{(\w+):-([^}]*)\}")


def compose_argv(service: str, env: dict[str, str]) -> list[str]:
    """The service's command with `${VAR:-default}` substituted as compose does."""
    command = yaml.safe_load(COMPOSE.read_text())["services"][service]["command"]
    return [VARIABLE.sub(lambda m: env.get(m[1]) or m[2], word) for word in command]


def replace_option(argv: list[str], option: str, value: str) -> list[str]:
    assert option in argv, f"{option} missing from {argv}"
    at = argv.index(option) + 1
    return argv[:at] + [value] + argv[at + 1:]


def sitl(argv: list[str]) -> list[str]:
    return [sys.executable, "-m", "fleet", *argv]   # what the image's ENTRYPOINT ["sitl"] runs


def wait_all_gone(pids: list[int], timeout_s: float) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if alive(p)]


def run_tool(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    done = subprocess.run(sitl(argv), cwd=cwd, capture_output=True, text=True, timeout=TOOL_WALL_S)
    assert done.returncode == 0, f"`sitl {' '.join(argv)}` exit {done.returncode}; stderr {done.stderr}"
    return done


def check_monitor_snapshot(endpoint: str, cwd: Path) -> None:
    argv = replace_option(compose_argv("monitor", {}), "--zenoh-connect", endpoint) + ["--once", "--json"]
    snapshot = json.loads(run_tool(argv, cwd).stdout)
    vehicles = {v["instance"]: v for v in snapshot["vehicles"]}
    assert sorted(vehicles) == [0], f"instances {sorted(vehicles)}"
    vehicle = vehicles[0]
    truth_hz = vehicle["rates_hz"].get("sitl/truth") or 0.0
    print(f"monitor: vehicle 0 mode {vehicle['mode']}, rates {vehicle['rates_hz']} Hz")
    assert isinstance(vehicle["mode"], str) and vehicle["mode"], f"vehicle 0 mode {vehicle['mode']!r}"
    assert truth_hz > MIN_TRUTH_HZ, f"sitl/0/truth at {truth_hz} Hz, expected > {MIN_TRUTH_HZ}; {vehicle['rates_hz']}"
    assert vehicle["stale"] == [] and vehicle["bad"] == {}, f"stale {vehicle['stale']}, bad {vehicle['bad']}"
    assert abs(vehicle["pos_ned_m"][2]) < 0.5, f"vehicle 0 at down {vehicle['pos_ned_m'][2]} m, not on the ground"


def check_recording(endpoint: str, cwd: Path) -> None:
    out = cwd / "flight.jsonl"
    argv = replace_option(compose_argv("recorder", {}), "--zenoh-connect", endpoint)
    run_tool(replace_option(argv, "--out", str(out)) + ["--duration", f"{RECORD_S:g}"], cwd)
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    truth = sum(1 for sample in lines[1:] if sample["key"] == "sitl/0/truth")
    print(f"recorder: {len(lines) - 1} samples in {RECORD_S:g} s, {truth} of sitl/0/truth")
    assert lines[0]["format"] == "mavsitl-recording", f"header {lines[0]}"
    assert truth / RECORD_S > MIN_TRUTH_HZ, f"{truth} truth samples in {RECORD_S} s, expected > {MIN_TRUTH_HZ} Hz"


@pytest.mark.timeout(360)
def test_compose_commands_against_a_stand_in_router(tmp_path, port_slot):
    endpoint = free_tcp_endpoint()
    router = open_router(endpoint)   # zenohd's part: a router on loopback the others join
    off = port_offset(port_slot)
    argv = replace_option(compose_argv("stack", {"SPEED": "0"}), "--zenoh-connect", endpoint)
    argv += ["--port-offset", str(off), "--log-dir", str(tmp_path / "logs")]
    with open(tmp_path / "stack.stderr", "w") as stderr:
        proc = subprocess.Popen(sitl(argv), cwd=tmp_path, stdout=subprocess.PIPE, stderr=stderr, text=True)
    try:
        started_s = time.monotonic()
        ready, lines = read_until_ready(proc, READY_WALL_S)
        assert ready is not None, (f"no ready line within {READY_WALL_S} s (exit {proc.poll()}); stdout {lines}; "
                                   f"stderr {(tmp_path / 'stack.stderr').read_text()[-3000:]}")
        print(f"ready after {time.monotonic() - started_s:.1f} s wall: {ready}")
        expected = (f"ready: 1 vehicle; GCS udp 127.0.0.1:{14550 + off} (sysid 1); "
                    f"API udp 127.0.0.1:{14540 + off}; zenoh {endpoint}")
        assert ready == expected, f"ready line {ready!r}, expected {expected!r}"
        tree = descendants(proc.pid)

        check_monitor_snapshot(endpoint, tmp_path)
        check_recording(endpoint, tmp_path)

        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=STOP_WALL_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the stack did not exit within {STOP_WALL_S} s of SIGINT")
        assert proc.returncode == 0, (f"exit code {proc.returncode} after SIGINT; "
                                      f"stderr {(tmp_path / 'stack.stderr').read_text()[-3000:]}")
        left = wait_all_gone(tree, GONE_WALL_S)
        assert not left, f"processes left after SIGINT: {[command_line(p) for p in left]}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
        proc.stdout.close()
        router.close()
