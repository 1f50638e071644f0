"""Process supervision for `sitl up` and `sitl demo`: start children, watch them, stop them all.

Each child runs in its own process group (so a stop reaches its own children too), with its
output in a log file, and on Linux with PR_SET_PDEATHSIG so the kernel kills it if the launcher
dies without cleaning up (killed by SIGKILL, crashed). Stopping is SIGTERM to every group, then
SIGKILL to whatever is still alive after a timeout.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

PR_SET_PDEATHSIG = 1  # linux/prctl.h
STOP_TIMEOUT_S = 5.0  # wall seconds between SIGTERM and SIGKILL
TAIL_LINES = 20  # log lines shown for a child that died


def _load_libc() -> ctypes.CDLL | None:
    if not sys.platform.startswith("linux"):
        return None
    return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)


_LIBC = _load_libc()


def die_with_parent_preexec(parent_pid: int) -> Callable[[], None] | None:
    """A preexec_fn asking the kernel to SIGKILL the child when its parent thread dies (Linux).

    If the parent is already gone by the time the child runs (a race the prctl man page
    describes), the child kills itself. None on other systems.
    """
    if _LIBC is None:
        return None
    libc = _LIBC

    def preexec() -> None:
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent_pid:
            os.kill(os.getpid(), signal.SIGKILL)

    return preexec


@dataclass
class Child:
    """One supervised process and its log."""

    name: str
    argv: list[str]
    log_path: Path
    process: subprocess.Popen

    @property
    def pid(self) -> int:
        return self.process.pid

    def exit_code(self) -> int | None:
        return self.process.poll()

    def log_tail(self, lines: int = TAIL_LINES) -> list[str]:
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError as exc:
            return [f"(log {self.log_path} unreadable: {exc})"]
        return text.splitlines()[-lines:]


@dataclass
class Supervisor:
    """Starts children into log_dir and stops them all; use as a context manager."""

    log_dir: Path
    stop_timeout_s: float = STOP_TIMEOUT_S
    children: list[Child] = field(default_factory=list)

    def __enter__(self) -> Supervisor:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop_all()

    def start(self, name: str, argv: Sequence[str], env: dict[str, str] | None = None) -> Child:
        """Start argv as `name`, output (stdout and stderr) appended to log_dir/name.log.

        Must be called from the main thread: PR_SET_PDEATHSIG fires when the *thread* that
        forked the child exits.
        """
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log_path = self.log_dir / f"{name}.log"
        child_env = dict(os.environ if env is None else env)
        child_env.setdefault("PYTHONUNBUFFERED", "1")  # log lines reach the file as they are written
        with open(log_path, "ab") as log:
            process = subprocess.Popen(
                list(argv),
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                env=child_env,
                process_group=0,
                preexec_fn=die_with_parent_preexec(os.getpid()),
                close_fds=True,
            )
        child = Child(name, list(argv), log_path, process)
        self.children.append(child)
        return child

    def dead_children(self) -> list[Child]:
        return [child for child in self.children if child.exit_code() is not None]

    def stop_all(self) -> list[str]:
        """SIGTERM every child's group, SIGKILL what is left after stop_timeout_s; returns notes."""
        notes: list[str] = []
        for child in self.children:
            _signal_group(child, signal.SIGTERM)
        deadline = time.monotonic() + self.stop_timeout_s
        for child in self.children:
            remaining_s = max(0.0, deadline - time.monotonic())
            try:
                child.process.wait(timeout=remaining_s)
            except subprocess.TimeoutExpired:
                notes.append(f"{child.name} (pid {child.pid}) ignored SIGTERM for {self.stop_timeout_s:g} s: killed")
        for child in self.children:
            # Also reaches grandchildren left in the group after the child itself exited.
            _signal_group(child, signal.SIGKILL)
            try:
                child.process.wait(timeout=self.stop_timeout_s)
            except subprocess.TimeoutExpired:
                notes.append(f"{child.name} (pid {child.pid}) survived SIGKILL")
        return notes


def _signal_group(child: Child, signum: int) -> None:
    try:
        os.killpg(child.pid, signum)  # process_group=0 made the child its group's leader
    except ProcessLookupError:
        pass
    except PermissionError:
        pass


class StopRequested(Exception):
    """SIGINT or SIGTERM arrived; carries the signal number."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def raise_on_stop_signals() -> Callable[[], None]:
    """Turn the first SIGINT or SIGTERM into StopRequested in the main thread (later ones are
    ignored so cleanup runs to the end); returns a function restoring the previous handlers."""

    fired = False

    def handler(signum: int, _frame: object) -> None:
        nonlocal fired
        if fired:  # a second Ctrl-C must not interrupt the cleanup the first one started
            return
        fired = True
        raise StopRequested(signum)

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}

    def restore() -> None:
        for sig, old in previous.items():
            signal.signal(sig, old)

    return restore
