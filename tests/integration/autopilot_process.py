"""`python -m autopilot run ...` as a child process for integration tests: stderr captured line by
line, bounded waits that show the log when they fail, and a guaranteed stop.

    with AutopilotProcesses() as procs:
        ap = procs.start("--hil", "udp:127.0.0.1:4999", "--no-zenoh", ...)
        ap.wait_for_line(r"sensors flowing", 10.0)
"""
from __future__ import annotations

import re

from child_process import REPO_ROOT, STOP_TIMEOUT_S, free_port
from child_process import ChildProcess as _Child

__all__ = ["REPO_ROOT", "STOP_TIMEOUT_S", "ChildProcess", "Processes", "free_port", "mavlink_port_args"]

SUMMARY_PATTERN = r"autopilot stopped: "


def mavlink_port_args() -> list[str]:
    """GCS and API ports of a test autopilot, all free loopback ports (no clash with a real GCS)."""
    return ["--gcs-remote-port", str(free_port()), "--gcs-bind-port", str(free_port()),
            "--api-remote-port", str(free_port()), "--api-bind-port", str(free_port())]


class ChildProcess(_Child):
    """A `python -m autopilot|sitl run` child; text() shows the last 60 lines by default."""

    TAIL_LINES = 60

    def text(self, last: int | None = TAIL_LINES) -> str:
        return super().text(last)

    def summary_value(self, name: str) -> int:
        """An integer `name=value` of the autopilot's exit summary line."""
        line = self.find_line(SUMMARY_PATTERN)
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
            child.clean_up()
