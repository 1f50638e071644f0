"""`python -m MODULE ...` as a child process for integration tests: stderr collected line by line
by a reader thread, bounded waits that show the log when they fail, and a guaranteed stop
(SIGTERM, then SIGKILL of the child's process group). Used by conftest.py (`sitl run`) and
autopilot_process.py (`autopilot run`); step_costs() reads the JSON line either logs at exit."""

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

from bench.fleetbench.step_costs import last_step_costs

REPO_ROOT = Path(__file__).resolve().parents[2]
STOP_TIMEOUT_S = 10.0       # wall: SIGTERM -> exit


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """A UDP (default) or TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, kind) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class ChildProcess:
    """A Python module run as a child (own session) with its stderr collected by a reader thread."""

    TAIL_LINES = 40   # stderr lines shown when a wait or a stop fails

    def __init__(self, module_args: list[str], name: str, env: dict | None = None) -> None:
        self.name = name
        self.proc = subprocess.Popen(
            [sys.executable, "-m", *module_args], cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            env={**os.environ, **(env or {})}, start_new_session=True)
        self.lines: list[str] = []
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._reader.start()

    def _read_stderr(self) -> None:
        for line in self.proc.stderr:
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def text(self, last: int | None = None) -> str:
        """The stderr lines so far (the last `last` of them if given), joined."""
        with self._changed:
            return "\n".join(self.lines if last is None else self.lines[-last:])

    @property
    def line_count(self) -> int:
        with self._changed:
            return len(self.lines)

    def find_line(self, pattern: str) -> str | None:
        regex = re.compile(pattern)
        with self._changed:
            return next((line for line in self.lines if regex.search(line)), None)

    def count(self, pattern: str) -> int:
        regex = re.compile(pattern)
        with self._changed:
            return sum(1 for line in self.lines if regex.search(line))

    def wait_for_line(self, pattern: str, timeout_s: float, after: int = 0) -> str:
        """The first stderr line (index >= after) matching pattern; AssertionError with the log
        after timeout_s or when the child exited without it."""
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
                    tail = "\n".join(self.lines[-self.TAIL_LINES:])
                    raise AssertionError(f"{self.name}: no stderr line matching {pattern!r} within "
                                         f"{timeout_s} s ({state}); last lines:\n{tail}")
                self._changed.wait(min(remaining, 0.2))

    def step_costs(self) -> dict:
        """The last step-costs JSON object in its stderr (bench/fleetbench/step_costs.py), of the
        process this child is named for ("sitl" or "autopilot"); AssertionError with the log
        when there is none."""
        record = last_step_costs(self.text(None), self.name)
        if record is None:
            raise AssertionError(f"{self.name}: no step-costs line; last lines:\n{self.text(self.TAIL_LINES)}")
        return record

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
            raise AssertionError(f"{self.name} did not exit within {timeout_s} s of signal {signum}; "
                                 f"last lines:\n{self.text(self.TAIL_LINES)}")
        self._reader.join(timeout_s)
        return self.proc.returncode

    def kill(self) -> None:
        """SIGKILL the child's process group if it still runs; bounded waits for it and the reader."""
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

    def clean_up(self) -> None:
        """At a test's end, whatever happened: SIGTERM, a bounded wait, then kill()."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                pass
        self.kill()
