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

Stacks on fixed ports take their port slot (stack_support.py) from a fixture:

    def test_y(port_slot, tmp_path):                     # one slot for the test
        with Stack(fast_stack_config(port_slot, tmp_path)) as stack: ...

    def test_z(port_slots):                              # several: each call is a new slot
        a, b = port_slots(), port_slots()

A module-scoped stack leases its slot from `slot_pool` (`with slot_pool.lease() as slot:`).
"""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))   # scripted_autopilot, child_process importable

from child_process import REPO_ROOT, ChildProcess, free_port  # noqa: E402
from stack_support import SlotPool  # noqa: E402

READY_TIMEOUT_S = 60.0      # wall: first start may compile the numba kernels
READY_PATTERN = r"sitl ready:"
SUMMARY_PATTERN = r"sitl stopped: "


def free_udp_port_number() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago."""
    return free_port(socket.SOCK_DGRAM)


def free_tcp_port_number() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    return free_port(socket.SOCK_STREAM)


@pytest.fixture
def free_udp_port():
    return free_udp_port_number


@pytest.fixture
def free_tcp_port():
    return free_tcp_port_number


@pytest.fixture(scope="session")
def slot_pool() -> SlotPool:
    """The port slots of this pytest-xdist worker (all of them without xdist)."""
    return SlotPool.for_this_worker()


@pytest.fixture
def port_slot(slot_pool):
    """A port slot of the test's own, given back when the test ends."""
    with slot_pool.lease() as slot:
        yield slot


@pytest.fixture
def port_slots(slot_pool):
    """Factory: each call takes one more port slot; all are given back when the test ends."""
    taken: list[int] = []

    def take() -> int:
        taken.append(slot_pool.take())
        return taken[-1]

    yield take
    for slot in taken:
        slot_pool.give_back(slot)


class SitlProcess(ChildProcess):
    """A `python -m sitl run ...` child with its stderr captured line by line."""

    def __init__(self, args: list[str], env: dict | None = None):
        super().__init__(["sitl", "run", *args], "sitl", env=env)
        self.args = ["-m", "sitl", "run", *args]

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


def _sitl_factory():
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
        sim.clean_up()


sitl_process = pytest.fixture(_sitl_factory)
sitl_process.__doc__ = _sitl_factory.__doc__
module_sitl_process = pytest.fixture(scope="module")(_sitl_factory)   # for a module-scoped stack
