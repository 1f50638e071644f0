"""`sitl up` as a user runs it: one ready line, clean stop on SIGTERM / SIGINT / launcher death."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from contract import busy_poll

from stack_support import alive, command_line, descendants, port_offset, read_until_ready
from fleet.zenoh_router import free_tcp_endpoint

REPO = Path(__file__).resolve().parents[2]
READY_WALL_S = 90.0  # first start compiles the physics with numba (cached afterwards)
STOP_WALL_S = 15.0  # SIGTERM to every child, SIGKILL after 5 s, then the router closes


def start_up(slot: int, tmp_path: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    zenoh = free_tcp_endpoint()
    listen = [] if "--zenoh-connect" in extra else ["--zenoh-listen", zenoh]   # both: a linked router
    argv = [sys.executable, "-m", "fleet", "up", "--speed", "0", "--port-offset", str(port_offset(slot)),
            *listen, "--log-dir", str(tmp_path / "logs"), *extra]
    proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, zenoh


def finish(proc: subprocess.Popen) -> tuple[str, str]:
    try:
        out, err = proc.communicate(timeout=STOP_WALL_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate(timeout=5)
    return out, err


def wait_all_gone(pids: list[int], timeout_s: float) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not any(alive(p) for p in pids):
            return []
        time.sleep(0.1)
    return [p for p in pids if alive(p)]


@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGINT], ids=["sigterm", "sigint"])
def test_two_vehicles_ready_line_and_clean_stop(tmp_path, port_slot, stop_signal):
    proc, zenoh = start_up(port_slot, tmp_path, "--vehicles", "2")
    try:
        t0 = time.monotonic()
        ready, lines = read_until_ready(proc, READY_WALL_S)
        took_s = time.monotonic() - t0
        if ready is None:
            proc.kill()
            out, err = finish(proc)
            pytest.fail(f"no ready line within {READY_WALL_S} s; stdout {lines + out.splitlines()}; stderr {err}")
        off = port_offset(port_slot)
        expected = (f"ready: 2 vehicles; GCS udp 127.0.0.1:{14550 + off} (sysid 1, 2); "
                    f"API udp 127.0.0.1:{14540 + off}, {14541 + off}; zenoh {zenoh}")
        assert ready == expected, f"ready line {ready!r}, expected {expected!r}"
        print(f"ready after {took_s:.1f} s wall: {ready}")
        tree = descendants(proc.pid)
        names = [command_line(p) for p in tree]
        assert sum(" run " in n and "sitl" in n for n in names) == 2, names
        assert sum(" run " in n and "autopilot" in n for n in names) == 2, names
        # two pairs need four cores; with fewer every child blocks for its peer instead of spinning
        blocking = busy_poll.from_environment() is None and 2 * 2 > busy_poll.cores_allowed()
        runs = [n for n in names if " run " in n]
        assert all(("--busy-poll-us 0" in n) == blocking for n in runs), (blocking, runs)
        proc.send_signal(stop_signal)
        out, err = finish(proc)
        assert proc.returncode == 0, f"exit code {proc.returncode} after {stop_signal.name}; stderr {err}"
        left = wait_all_gone(tree, 5.0)
        assert not left, f"processes left after {stop_signal.name}: {[command_line(p) for p in left]}"
        assert "ready:" not in out, "exactly one ready line"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


def test_children_die_with_a_killed_launcher(tmp_path, port_slot):
    proc, _ = start_up(port_slot, tmp_path)
    try:
        ready, lines = read_until_ready(proc, READY_WALL_S)
        assert ready is not None, f"no ready line: {lines}"
        tree = descendants(proc.pid)
        assert len(tree) >= 2, [command_line(p) for p in tree]
        proc.kill()  # SIGKILL: the launcher runs no cleanup, PR_SET_PDEATHSIG must do it
        proc.wait(timeout=5)
        left = wait_all_gone(tree, 5.0)
        assert not left, f"orphans after SIGKILL of the launcher: {[command_line(p) for p in left]}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


def test_a_child_failing_at_start_is_reported_and_everything_stops(tmp_path, port_slot):
    proc, _ = start_up(port_slot, tmp_path, "--airframe", "no_such_airframe")
    out, err = finish(proc)
    assert proc.returncode == 1, f"exit code {proc.returncode}; stdout {out}; stderr {err}"
    assert "stopped unexpectedly" in err and "no_such_airframe" in err, err
    assert "ready:" not in out, out
    assert not descendants(proc.pid)


def test_router_port_in_use_is_a_clear_error(tmp_path, port_slot):
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        endpoint = f"tcp/127.0.0.1:{busy.getsockname()[1]}"
        argv = [sys.executable, "-m", "fleet", "up", "--port-offset", str(port_offset(port_slot)), "--zenoh-listen", endpoint,
                "--log-dir", str(tmp_path / "logs")]
        done = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=30)
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert f"cannot listen on {endpoint}" in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_bad_arguments_are_refused_without_traceback(tmp_path):
    for bad, message in ((["--vehicles", "0"], "--vehicles 0"), (["--speed", "-1"], "--speed -1"),
                         (["--zenoh-listen", "udp7447"], "not of the form")):
        done = subprocess.run([sys.executable, "-m", "fleet", "up", *bad, "--log-dir", str(tmp_path)],
                              cwd=REPO, capture_output=True, text=True, timeout=30)
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr, (bad, done.stderr)


def test_joining_an_existing_router(tmp_path, port_slot):
    """--zenoh-connect: no embedded router; the children publish through the given one. The
    stack is started first and waits for the router (as under docker compose), saying so."""
    import json

    from fleet.zenoh_router import open_router

    endpoint = free_tcp_endpoint()
    proc, _ = start_up(port_slot, tmp_path, "--zenoh-connect", endpoint)
    time.sleep(2.0)                                # the router comes up late
    router = open_router(endpoint)
    truth_times_us: list[int] = []
    sub = router.declare_subscriber("sitl/0/truth", lambda s: truth_times_us.append(json.loads(s.payload.to_bytes())["time_usec"]))
    try:
        ready, lines = read_until_ready(proc, READY_WALL_S)
        assert ready is not None and ready.endswith(f"zenoh {endpoint}"), (ready, lines)
        assert any("waiting for the Zenoh router" in line for line in lines), lines
        deadline = time.monotonic() + 10
        while len(truth_times_us) < 50 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(truth_times_us) >= 50, f"{len(truth_times_us)} truth samples through the external router"
        proc.send_signal(signal.SIGTERM)
        _, err = finish(proc)
        assert proc.returncode == 0, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
        sub.undeclare()
        router.close()


def test_a_child_dying_after_ready_stops_the_stack(tmp_path, port_slot):
    proc, _ = start_up(port_slot, tmp_path)
    try:
        ready, lines = read_until_ready(proc, READY_WALL_S)
        assert ready is not None, lines
        tree = descendants(proc.pid)
        autopilot = next(p for p in tree if "autopilot" in command_line(p) and " run " in command_line(p))
        os.kill(autopilot, signal.SIGKILL)
        out, err = finish(proc)
        assert proc.returncode == 1, f"exit code {proc.returncode}; stderr {err}"
        assert "autopilot0 (exit code -9) stopped unexpectedly" in err and "last lines of" in err, err
        left = wait_all_gone(tree, 5.0)
        assert not left, f"left running: {[command_line(p) for p in left]}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
