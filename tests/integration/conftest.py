"""Shared fixtures for integration tests: free loopback ports and `sitl run` subprocesses with
bounded waits and guaranteed cleanup.

    def test_x(sitl_process, free_udp_port):
        port = free_udp_port()
        sim = sitl_process("--hil-port", str(port), "--speed", "0")   # waits for the ready line
        ...
        rc = sim.stop()                                              # SIGTERM, bounded wait

Every process started through `sitl_process` is stopped (SIGTERM, then SIGKILL) when the test
ends, whatever happens in the test. The sim's stderr is collected by a reader thread; tests
wait for lines with `wait_for_line(pattern, timeout_s)`.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))   # scripted_autopilot importable

READY_TIMEOUT_S = 60.0      # wall: first start may compile the numba kernels
STOP_TIMEOUT_S = 10.0       # wall: SIGTERM -> exit
READY_PATTERN = r"sitl ready:"
SUMMARY_PATTERN = r"sitl stopped: "


def _free_port(kind: int) -> int:
    with socket.socket(socket.AF_INET, kind) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def free_udp_port_number() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago."""
    return _free_port(socket.SOCK_DGRAM)


def free_tcp_port_number() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    return _free_port(socket.SOCK_STREAM)


@pytest.fixture
def free_udp_port():
    return free_udp_port_number


@pytest.fixture
def free_tcp_port():
    return free_tcp_port_number


class SitlProcess:
    """A `python -m sitl run ...` child with its stderr captured line by line."""

    def __init__(self, args: list[str], env: dict | None = None):
        self.args = ["-m", "sitl", "run", *args]
        self.proc = subprocess.Popen(
            [sys.executable, *self.args], cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            env={**os.environ, **(env or {})}, start_new_session=True)
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._reader.start()

    def _read_stderr(self) -> None:
        for line in self.proc.stderr:
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def text(self) -> str:
        with self._lock:
            return "\n".join(self.lines)

    def find_line(self, pattern: str) -> str | None:
        regex = re.compile(pattern)
        with self._lock:
            return next((line for line in self.lines if regex.search(line)), None)

    def wait_for_line(self, pattern: str, timeout_s: float) -> str:
        """The first stderr line matching `pattern`; AssertionError with the log after timeout_s."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        with self._changed:
            seen = 0
            while True:
                for line in self.lines[seen:]:
                    if regex.search(line):
                        return line
                seen = len(self.lines)
                remaining = deadline - time.monotonic()
                exited = self.proc.poll() is not None and not self._reader.is_alive()
                if remaining <= 0 or exited:
                    log = "\n".join(self.lines[-40:])
                    state = f"exited with {self.proc.returncode}" if exited else "still running"
                    raise AssertionError(f"no stderr line matching {pattern!r} within {timeout_s} s "
                                         f"(sitl {state}); last lines:\n{log}")
                self._changed.wait(min(remaining, 0.2))

    def send_signal(self, signum: int) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signum)

    def stop(self, signum: int = signal.SIGTERM, timeout_s: float = STOP_TIMEOUT_S) -> int:
        """Send `signum`, wait for the exit (bounded), kill if needed; the exit status."""
        self.send_signal(signum)
        try:
            self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"sitl did not exit within {timeout_s} s of signal {signum}; "
                                 f"last lines:\n{self.text()[-3000:]}")
        self._reader.join(timeout_s)
        return self.proc.returncode

    def kill(self) -> None:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            self.proc.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            pass
        self._reader.join(STOP_TIMEOUT_S)

    def summary_counters(self) -> dict[str, int]:
        """The counters of the summary line printed at exit (`name=value` pairs)."""
        line = self.find_line(SUMMARY_PATTERN)
        if line is None:
            raise AssertionError(f"no summary line in sitl's stderr:\n{self.text()[-3000:]}")
        section = line.split("counters:", 1)[1].split("per_step_us:", 1)[0]
        return {k: int(v) for k, v in (item.split("=") for item in section.split())}


def run_sitl_command(*args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    """`python -m sitl ARGS` to completion (bounded), output captured."""
    return subprocess.run([sys.executable, "-m", "sitl", *args], cwd=REPO_ROOT,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=timeout_s)


@pytest.fixture
def sitl_process():
    """Factory: start `sitl run ARGS`, wait for its ready line; every child is stopped at the end."""
    started: list[SitlProcess] = []

    def start(*args: str, wait_ready: bool = True, env: dict | None = None) -> SitlProcess:
        sim = SitlProcess(list(args), env=env)
        started.append(sim)
        if wait_ready:
            sim.wait_for_line(READY_PATTERN, READY_TIMEOUT_S)
        return sim

    yield start
    for sim in started:
        if sim.proc.poll() is None:
            sim.send_signal(signal.SIGTERM)
            try:
                sim.proc.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                pass
        sim.kill()
