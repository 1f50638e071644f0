"""`python -m autopilot run ...` as a child process for integration tests: stderr captured line by
line, bounded waits that show the log when they fail, and a guaranteed stop.

    with AutopilotProcesses() as procs:
        ap = procs.start("--hil", "udp:127.0.0.1:4999", "--no-zenoh", ...)
        ap.wait_for_line(r"sensors flowing", 10.0)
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

REPO_ROOT = Path(__file__).resolve().parents[2]
STOP_TIMEOUT_S = 10.0
SUMMARY_PATTERN = r"autopilot stopped: "


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def mavlink_port_args() -> list[str]:
    """GCS and API ports of a test autopilot, all free loopback ports (no clash with a real GCS)."""
    return ["--gcs-remote-port", str(free_port()), "--gcs-bind-port", str(free_port()),
            "--api-remote-port", str(free_port()), "--api-bind-port", str(free_port())]


class ChildProcess:
    """A Python module run as a child with its stderr collected by a reader thread."""

    def __init__(self, module_args: list[str], name: str) -> None:
        self.name = name
        self.proc = subprocess.Popen(
            [sys.executable, "-m", *module_args], cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=dict(os.environ),
            start_new_session=True)
        self.lines: list[str] = []
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def text(self, last: int = 60) -> str:
        with self._changed:
            return "\n".join(self.lines[-last:])

    def count(self, pattern: str) -> int:
        regex = re.compile(pattern)
        with self._changed:
            return sum(1 for line in self.lines if regex.search(line))

    def wait_for_line(self, pattern: str, timeout_s: float, after: int = 0) -> str:
        """The first stderr line (index >= after) matching pattern; AssertionError with the log."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        seen = after
        with self._changed:
            while True:
                for line in self.lines[seen:]:
                    if regex.search(line):
                        return line
                seen = max(seen, len(self.lines))
                remaining = deadline - time.monotonic()
                exited = self.proc.poll() is not None and not self._reader.is_alive()
                if remaining <= 0 or exited:
                    state = f"exited with {self.proc.returncode}" if exited else "still running"
                    raise AssertionError(f"{self.name}: no stderr line matching {pattern!r} within "
                                         f"{timeout_s} s ({state}); last lines:\n{self.text()}")
                self._changed.wait(min(remaining, 0.2))

    @property
    def line_count(self) -> int:
        with self._changed:
            return len(self.lines)

    def stop(self, signum: int = signal.SIGTERM, timeout_s: float = STOP_TIMEOUT_S) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signum)
        try:
            self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"{self.name} did not exit within {timeout_s} s of signal {signum}; "
                                 f"last lines:\n{self.text()}")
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

    def summary_value(self, name: str) -> int:
        """An integer `name=value` of the autopilot's exit summary line."""
        with self._changed:
            line = next((l for l in self.lines if re.search(SUMMARY_PATTERN, l)), None)
        if line is None:
            raise AssertionError(f"{self.name}: no summary line; last lines:\n{self.text()}")
        match = re.search(rf"\b{name}=(\d+)", line)
        if match is None:
            raise AssertionError(f"{self.name}: no {name}= in the summary: {line}")
        return int(match.group(1))


class Processes:
    """Starts children; stops every one of them on exit, whatever happened."""

    def __init__(self) -> None:
        self.children: list[ChildProcess] = []

    def autopilot(self, *args: str) -> ChildProcess:
        child = ChildProcess(["autopilot", "run", *args], "autopilot")
        self.children.append(child)
        return child

    def sitl(self, *args: str, ready_timeout_s: float = 60.0) -> ChildProcess:
        child = ChildProcess(["sitl", "run", *args], "sitl")
        self.children.append(child)
        child.wait_for_line(r"sitl ready:", ready_timeout_s)
        return child

    def __enter__(self) -> "Processes":
        return self

    def __exit__(self, *exc) -> None:
        for child in self.children:
            if child.proc.poll() is None:
                child.proc.send_signal(signal.SIGTERM)
                try:
                    child.proc.wait(STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    pass
            child.kill()
