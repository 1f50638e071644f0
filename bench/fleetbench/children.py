"""The bench's own `sitl` subcommands (recorder, monitor) as subprocesses: start, wait for a
line, stop."""
from __future__ import annotations

import queue
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def sitl_command(stderr_path: Path, *argv: str) -> subprocess.Popen:
    """`python -m fleet ARGV` (the `sitl` command) from the repository, stdout piped, stderr to stderr_path."""
    with open(stderr_path, "w") as stderr:   # a file: a full stderr pipe would stall the child
        return subprocess.Popen([sys.executable, "-m", "fleet", *argv], cwd=REPO, text=True,
                                stdout=subprocess.PIPE, stderr=stderr)


def wait_for_line(proc: subprocess.Popen, pattern: str, timeout_s: float) -> list[str]:
    """stdout lines of proc up to the first matching pattern; RuntimeError if none in time."""
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        for line in proc.stdout:
            lines.put(line)
            if re.search(pattern, line):
                return
        lines.put(None)
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout_s)
    seen = []
    while not lines.empty():
        line = lines.get()
        if line is None:
            break
        seen.append(line.rstrip("\n"))
    if reader.is_alive() or not seen or not re.search(pattern, seen[-1]):
        raise RuntimeError(f"no line matching {pattern!r} within {timeout_s:g} s: {seen}")
    return seen


def stop_process(proc: subprocess.Popen, timeout_s: float) -> str:
    """SIGINT, then SIGKILL after timeout_s; the rest of its stdout."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=timeout_s)[0] or ""
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate(timeout=5)[0] or ""
