"""CPU accounting from /proc: the bench's process tree by role, the run-queue wait of each
process's main thread, and the whole machine's busy cores."""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

CLOCK_TICKS_PER_S = os.sysconf("SC_CLK_TCK")
ROOT_ROLE = "bench (router, launcher)"
# (module, subcommand, role) of the stack's and the bench's children, by their command line
CHILD_ROLES = (("sitl", "run", "sitl run"), ("autopilot", "run", "autopilot run"),
               ("fleet", "record", "sitl record"), ("fleet", "monitor", "sitl monitor"))


def _stat_fields(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[1].split()   # fields from 3 (state) on: index = field - 3


def process_tree(root_pid: int) -> list[int]:
    """root_pid and every live process below it."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _stat_fields(int(entry.name))
            if fields is not None:
                children.setdefault(int(fields[1]), []).append(int(entry.name))
    found, todo = [root_pid], [root_pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def role_of(pid: int, root_pid: int) -> str:
    if pid == root_pid:
        return ROOT_ROLE
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return "other"
    words = [w.decode(errors="replace") for w in argv]
    for module, command, role in CHILD_ROLES:
        if module in words and command in words[words.index(module):]:
            return role
    return "other"


def run_queue_wait_ns(pid: int) -> int:
    """Nanoseconds the main thread of pid (the loop of every process here) spent runnable but
    waiting for a CPU (/proc/PID/schedstat, second field)."""
    try:
        return int(Path(f"/proc/{pid}/schedstat").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return 0


@dataclass(frozen=True)
class ProcessSample:
    role: str
    cpu_ticks: int      # utime + stime, clock ticks
    wait_ns: int        # run-queue wait of its main thread


def sample_tree(root_pid: int) -> dict[int, ProcessSample]:
    """pid -> what /proc says of it now, for the whole tree."""
    samples = {}
    for pid in process_tree(root_pid):
        fields = _stat_fields(pid)
        if fields is not None:
            samples[pid] = ProcessSample(role_of(pid, root_pid), int(fields[11]) + int(fields[12]),
                                         run_queue_wait_ns(pid))
    return samples


def machine_idle_s() -> float:
    """Seconds all cores spent idle since boot (idle + iowait of /proc/stat). The idle figures
    are measured at each idle entry and exit, while the busy ones are sampled at timer ticks and
    miss short bursts (a lockstep loop's 250 Hz wake-ups), so busy time is taken as the rest."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return (values[3] + values[4]) / CLOCK_TICKS_PER_S


@dataclass
class CpuWindow:
    """CPU used and run-queue waits between start() and stop(), by role (processes alive at
    both ends); shares are of one core / of the wall time."""
    root_pid: int
    wall_s: float = 0.0
    by_role: dict[str, list[float]] = field(default_factory=dict)     # role -> CPU share per process
    wait_by_role: dict[str, list[float]] = field(default_factory=dict)  # role -> run-queue wait share
    machine_busy_cores: float = 0.0

    def start(self) -> None:
        self._t0 = time.monotonic()
        self._samples0 = sample_tree(self.root_pid)
        self._idle0_s = machine_idle_s()

    def stop(self) -> None:
        self.wall_s = time.monotonic() - self._t0
        samples1 = sample_tree(self.root_pid)
        idle_cores = (machine_idle_s() - self._idle0_s) / self.wall_s
        self.machine_busy_cores = max((os.cpu_count() or 1) - idle_cores, 0.0)
        for pid, now in samples1.items():
            before = self._samples0.get(pid)
            if before is None:
                continue
            used_s = (now.cpu_ticks - before.cpu_ticks) / CLOCK_TICKS_PER_S
            self.by_role.setdefault(now.role, []).append(used_s / self.wall_s)
            waited_s = (now.wait_ns - before.wait_ns) * 1e-9
            self.wait_by_role.setdefault(now.role, []).append(waited_s / self.wall_s)

    @property
    def tree_cores(self) -> float:
        return sum(sum(shares) for shares in self.by_role.values())
