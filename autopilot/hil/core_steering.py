"""Keep the autopilot off the simulator's CPU core in lockstep (Linux).

In lockstep the simulator and the autopilot take turns; each busy-polls briefly for the other's
message. When the kernel places both on one core (it prefers the waker's core for the process a
socket write wakes), the simulator's step and its polling run while the autopilot waits to be
scheduled: the reply's `send` then takes the simulator's whole step (100-200 us instead of
~10 us) and the pair runs at about half the speed it reaches on two cores. Once on separate
cores, each answer arrives while the other side is still polling, nobody sleeps, and they stay
apart.

SendTimer watches the wall time of the HIL_ACTUATOR_CONTROLS send. When its mean over
WINDOW sends is above SHARED_CORE_SEND_S, the autopilot moves itself to another allowed CPU
(sched_setaffinity to that one CPU migrates it at once) and, on the next send, gives the kernel
back the full set of CPUs it had (no pinning: the kernel may move it again). At most one move per
MIN_MOVE_INTERVAL_S of wall time; off where fewer than two CPUs are allowed or the calls fail.
"""
from __future__ import annotations

import logging
import os
import time
from typing import Callable

log = logging.getLogger("autopilot.core_steering")  # the name log lines have always carried

WINDOW = 128                     # sends averaged per decision
SHARED_CORE_SEND_S = 60e-6       # a loopback UDP send costs ~5-15 us; a preempted one the peer's step
MIN_MOVE_INTERVAL_S = 2.0        # wall: at most one move per this long


def current_cpu() -> int | None:
    """The CPU this process last ran on (/proc/self/stat field 39), None if unknown."""
    try:
        with open("/proc/self/stat", "rb") as f:
            stat = f.read()
        return int(stat.rsplit(b")", 1)[1].split()[36])
    except (OSError, ValueError, IndexError):
        return None


class SendTimer:
    """note(send_s) once per HIL reply; moves the process when the sends say it shares a core."""

    __slots__ = ("enabled", "moves", "_sum_s", "_count", "_allowed", "_restore", "_last_move_s", "_clock")

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self.moves = 0
        self._sum_s = 0.0
        self._count = 0
        self._restore = False
        self._last_move_s = -MIN_MOVE_INTERVAL_S
        try:
            self._allowed = frozenset(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            self._allowed = frozenset()
        self.enabled = len(self._allowed) >= 2

    def note(self, send_s: float) -> None:
        if not self.enabled:
            return
        if self._restore:
            self._restore = False
            self._set_affinity(self._allowed)
        self._sum_s += send_s
        self._count += 1
        if self._count < WINDOW:
            return
        mean_s = self._sum_s / self._count
        self._sum_s = 0.0
        self._count = 0
        now = self._clock()
        if mean_s > SHARED_CORE_SEND_S and now - self._last_move_s >= MIN_MOVE_INTERVAL_S:
            self._last_move_s = now
            self._move(mean_s)

    def _move(self, mean_s: float) -> None:
        cpu = current_cpu()
        others = sorted(c for c in self._allowed if c != cpu)
        if cpu is None or not others:
            return
        target = others[self.moves % len(others)]
        if self._set_affinity({target}):
            self.moves += 1
            self._restore = True
            log.info("HIL replies took %.0f us to send (the simulator shares CPU %d): moved to CPU %d",
                     mean_s * 1e6, cpu, target)

    def _set_affinity(self, cpus) -> bool:
        try:
            os.sched_setaffinity(0, cpus)
            return True
        except OSError as exc:
            self.enabled = False
            log.warning("CPU steering off: sched_setaffinity failed (%s)", exc)
            return False
