"""`autopilot run` usage errors: one line on stderr naming the problem, exit status 2, no traceback."""
from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from autopilot_process import REPO_ROOT


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "autopilot", "run", "--no-zenoh", *args], cwd=REPO_ROOT,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("args, words", [
    (("--airframe", "no_such_frame"), "--airframe no_such_frame"),
    (("--hil", "serial:/dev/ttyS0"), "--hil"),
    (("--hil", "udp:127.0.0.1:99999"), "port 99999"),
    (("--instance", "-1"), "instance"),
    (("--hil-timeout", "0"), "--hil-timeout"),
    (("--busy-poll-us", "-1"), "--busy-poll-us: expected microseconds 0..10000, got '-1'"),
])
def test_bad_arguments_exit_2_with_one_clear_line(args, words):
    result = _run(*args)
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert words in result.stderr and "Traceback" not in result.stderr, result.stderr


def test_port_in_use_is_a_clear_error():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        port = busy.getsockname()[1]
        result = _run("--gcs-bind-port", str(port))
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert f"127.0.0.1:{port}" in result.stderr and "Traceback" not in result.stderr, result.stderr


def test_a_bad_busy_poll_variable_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("MAVSITL_BUSY_POLL_US", "spin")
    result = _run()
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert "MAVSITL_BUSY_POLL_US: expected microseconds 0..10000, got 'spin'" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr, result.stderr
