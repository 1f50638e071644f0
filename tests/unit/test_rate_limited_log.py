"""contract/rate_limited_log.py: one line (or one allowed report) per category per interval of its
clock, the suppressed ones counted in the next line; a clock that goes back starts over."""
from __future__ import annotations

import logging

from contract.rate_limited_log import RateLimitedLog


class Clock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


def test_allow_gates_each_category_once_per_interval():
    clock = Clock()
    gate = RateLimitedLog(logging.getLogger("test.gate"), interval_s=5.0, clock=clock)
    assert gate.allow("frame") and gate.allow("quaternion"), "categories are independent"
    clock.now_s += 4.9
    assert not gate.allow("frame")
    clock.now_s += 0.1
    assert gate.allow("frame"), "5 s after the last allowed one"
    clock.now_s = 1.0                                   # a simulation restarted from zero
    assert gate.allow("frame"), "a clock that went back does not hold the report back"


def test_warning_says_how_many_were_suppressed(caplog):
    clock = Clock()
    limited = RateLimitedLog(logging.getLogger("test.limited"), interval_s=5.0, clock=clock)
    with caplog.at_level(logging.WARNING, logger="test.limited"):
        for _ in range(4):
            limited.warning("frame", "bad frame %d", 7)
        clock.now_s += 5.0
        limited.warning("frame", "bad frame %d", 8)
    assert caplog.messages == ["bad frame 7", "bad frame 8 (+3 more frame since last report)"], caplog.messages
