"""Core steering: the autopilot moves itself off the simulator's core when its HIL replies take
a simulator step to send, gives the kernel its CPUs back at once, and never acts on fast sends,
more than once per interval, or with a single CPU."""
from __future__ import annotations

import pytest

from autopilot.hil import core_steering as cs


class FakeOs:
    def __init__(self, allowed, cpu=0):
        self.allowed = set(allowed)
        self.cpu = cpu
        self.calls = []

    def install(self, monkeypatch):
        monkeypatch.setattr(cs.os, "sched_getaffinity", lambda pid: set(self.allowed))
        monkeypatch.setattr(cs.os, "sched_setaffinity", self._set)
        monkeypatch.setattr(cs, "current_cpu", lambda: self.cpu)

    def _set(self, pid, cpus):
        assert pid == 0
        self.calls.append(set(cpus))
        if len(cpus) == 1:
            self.cpu = next(iter(cpus))


def _feed(timer, send_s, n=cs.WINDOW):
    for _ in range(n):
        timer.note(send_s)


def test_slow_sends_move_the_process_to_another_cpu_then_unpin(monkeypatch):
    fake = FakeOs({0, 1}, cpu=0)
    fake.install(monkeypatch)
    now = [100.0]
    timer = cs.SendTimer(clock=lambda: now[0])
    _feed(timer, 150e-6)                          # the simulator's step inside every send
    assert fake.calls == [{1}] and timer.moves == 1, fake.calls
    timer.note(10e-6)
    assert fake.calls == [{1}, {0, 1}], "the full CPU set must come back on the next send"
    _feed(timer, 150e-6)                          # still slow, but within MIN_MOVE_INTERVAL_S
    assert timer.moves == 1, fake.calls
    now[0] += cs.MIN_MOVE_INTERVAL_S
    _feed(timer, 150e-6)
    assert timer.moves == 2 and fake.calls[-2:] == [{0}, {0, 1}], fake.calls


def test_fast_sends_and_single_cpu_do_nothing(monkeypatch):
    fake = FakeOs({0, 1})
    fake.install(monkeypatch)
    timer = cs.SendTimer(clock=lambda: 100.0)
    _feed(timer, 12e-6, 10 * cs.WINDOW)
    assert fake.calls == [] and timer.moves == 0
    single = FakeOs({3}, cpu=3)
    single.install(monkeypatch)
    timer = cs.SendTimer(clock=lambda: 100.0)
    assert not timer.enabled
    _feed(timer, 500e-6)
    assert single.calls == []


def test_a_failing_setaffinity_turns_steering_off(monkeypatch):
    fake = FakeOs({0, 1})
    fake.install(monkeypatch)

    def refuse(pid, cpus):
        raise PermissionError(1, "Operation not permitted")
    monkeypatch.setattr(cs.os, "sched_setaffinity", refuse)
    timer = cs.SendTimer(clock=lambda: 100.0)
    _feed(timer, 200e-6)
    assert not timer.enabled and timer.moves == 0
    _feed(timer, 200e-6)                          # off: no further attempts, no exceptions


def test_current_cpu_reads_this_process():
    import os
    cpu = cs.current_cpu()
    assert cpu is not None and cpu in os.sched_getaffinity(0), cpu
