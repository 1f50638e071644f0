"""Helpers for the end-to-end tests that run whole stacks: per-test ports, process trees.

Every test that starts a stack takes its own `slot`, so its UDP ports never collide with another
test's: slot k shifts every port of the default layout by 3000 + 100 k. With 100 per slot the
ranges of one stack (HIL 4560+i, API 14540+i, GCS 14550, local 14580+i and 18570+i, i < 10)
never reach the next slot's, and every port stays below Linux's ephemeral range (32768+).

Slots in use: test_stack_up 0-5 and 8-9, test_stack_demo 6-7, test_gcs_scripts 10-19, test_flight_* 20-49, test_autopilot_* 50-54, test_record_plot 55, test_monitor 56-59,
test_docker_commands 60-61, test_mavlink_bridge 62-63, test_fleet_routers 64-65, test_record_reconnect 66-67.
"""

from __future__ import annotations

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
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        readable, _, _ = select.select([proc.stdout], [], [], 0.5)
        if readable:
            line = proc.stdout.readline()
            if not line:
                return None, lines
            lines.append(line.rstrip("\n"))
            if line.startswith("ready:"):
                return line.rstrip("\n"), lines
        elif proc.poll() is not None:
            return None, lines
    return None, lines
