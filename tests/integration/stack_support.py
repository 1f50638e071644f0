"""Helpers for the end-to-end tests that run whole stacks: per-test ports, process trees.

A test that starts a stack on fixed ports takes a *slot* from the `port_slot` / `port_slots`
fixtures (tests/integration/conftest.py), never a number of its own: slot k shifts every port of
the default layout by 3000 + 100 k. With 100 per slot the ranges of one stack (HIL 4560+i, API
14540+i, GCS 14550, local 14580+i and 18570+i, i < 10) never reach the next slot's, and every
port stays below Linux's ephemeral range (32768+), where the OS-chosen free ports live.

The slots 0..MAX_SLOT are split into one disjoint range per pytest-xdist worker
(`worker_slot_range`); within a worker, `SlotPool` hands out the free slots of its range in turn
(round robin, so a slot just given back is the last to be reused) and takes each back when its
test (or module, for a module-scoped stack) is done: no two tests running at the same time ever
share a slot.
"""

from __future__ import annotations

import contextlib
import os
import select
import subprocess
import time
from pathlib import Path

from fleet.stack import StackConfig, StackPorts
from fleet.zenoh_router import free_tcp_endpoint

PORT_OFFSET_BASE = 3000
PORT_OFFSET_STEP = 100
MAX_SLOT = 100  # 18570 + 3000 + 100*100 + 9 = 31579 < 32768


def port_offset(slot: int) -> int:
    if not 0 <= slot <= MAX_SLOT:
        raise ValueError(f"slot {slot} outside 0..{MAX_SLOT}")
    return PORT_OFFSET_BASE + PORT_OFFSET_STEP * slot


def worker_slot_range(worker_id: str | None, worker_count: int) -> range:
    """The slots of one pytest-xdist worker ("gw0", "gw1", ...; None without xdist): the
    slots 0..MAX_SLOT cut into worker_count equal disjoint ranges."""
    index = 0 if worker_id is None else int(worker_id.removeprefix("gw"))
    count = max(1, worker_count)
    if not 0 <= index < count:
        raise ValueError(f"worker {worker_id!r} outside the {count} workers")
    per_worker = (MAX_SLOT + 1) // count
    return range(index * per_worker, (index + 1) * per_worker)


class SlotPool:
    """Hands out the slots of one range, each to one holder at a time."""

    def __init__(self, slots: range):
        self.slots = slots
        self._taken: set[int] = set()
        self._next = 0            # index in slots where the search for a free one starts

    @classmethod
    def for_this_worker(cls) -> "SlotPool":
        """The pool of this process's xdist worker (PYTEST_XDIST_WORKER / _COUNT), or all slots."""
        worker = os.environ.get("PYTEST_XDIST_WORKER")
        count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
        return cls(worker_slot_range(worker, count))

    def take(self) -> int:
        n = len(self.slots)
        for i in range(n):
            slot = self.slots[(self._next + i) % n]
            if slot not in self._taken:
                self._taken.add(slot)
                self._next = (self._next + i + 1) % n
                return slot
        raise RuntimeError(f"all {n} port slots {self.slots} are in use")

    def give_back(self, slot: int) -> None:
        self._taken.discard(slot)

    @contextlib.contextmanager
    def lease(self):
        """A slot for the duration of the with-block."""
        slot = self.take()
        try:
            yield slot
        finally:
            self.give_back(slot)


def ports_for_slot(slot: int) -> StackPorts:
    return StackPorts.offset(port_offset(slot))


def fast_stack_config(slot: int, tmp_path: Path, **overrides) -> StackConfig:
    """A --speed 0 stack on the slot's ports, its own router port, logs under tmp_path."""
    fields = dict(speed=0.0, ports=ports_for_slot(slot), zenoh_listen=free_tcp_endpoint(),
                  log_dir=tmp_path / "logs", ready_timeout_s=90.0)
    fields.update(overrides)
    return StackConfig(**fields)


def alive(pid: int) -> bool:
    """True while pid exists and is not a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def parent_of(pid: int) -> int | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    return int(stat.rsplit(")", 1)[1].split()[1])


def descendants(root_pid: int) -> list[int]:
    """Every live process below root_pid (children, grandchildren ...), from /proc."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            parent = parent_of(int(entry.name))
            if parent is not None:
                children.setdefault(parent, []).append(int(entry.name))
    found, todo = [], [root_pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return [pid for pid in found if alive(pid)]


def command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
    except (FileNotFoundError, ProcessLookupError):
        return "(gone)"


def read_until_ready(proc: subprocess.Popen, timeout_s: float) -> tuple[str | None, list[str]]:
    """(the ready line or None, every stdout line seen), bounded by timeout_s."""
    return read_until_line(proc, "ready:", timeout_s)


def read_until_line(proc: subprocess.Popen, prefix: str, timeout_s: float) -> tuple[str | None, list[str]]:
    """(the first stdout line starting with prefix, or None; every stdout line seen), bounded by
    timeout_s wall seconds."""
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        readable, _, _ = select.select([proc.stdout], [], [], 0.5)
        if readable:
            line = proc.stdout.readline()
            if not line:
                return None, lines
            lines.append(line.rstrip("\n"))
            if line.startswith(prefix):
                return line.rstrip("\n"), lines
        elif proc.poll() is not None:
            return None, lines
    return None, lines
    return None, lines
