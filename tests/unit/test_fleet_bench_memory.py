"""The fleet bench's memory figures (bench/fleetbench/memory.py): /proc read right for a live
process (this one), nothing for a gone one, the worst pair and its verdict from the samples."""
from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np

from bench.fleetbench.memory import (PAIR_RSS_LIMIT_MB, ProcessMemory, memory_lines, memory_verdict,
                                     process_memory, sample_memory, worst_pair_rss_mb)


def test_this_process_reads_plausible_figures():
    now = process_memory(os.getpid(), "test")
    assert now is not None
    assert 5.0 < now.rss_mb < 50_000.0, now
    assert now.peak_rss_mb >= now.rss_mb - 1e-9, now    # both from one read of /proc/PID/status
    # PSS shares every resident page, so it is at most the RSS (read a moment apart: 1 MB of slack)
    assert 0.0 < now.pss_mb <= now.rss_mb + 1.0, now


GROWTH_PROBE = """
import os, sys
import numpy as np
from bench.fleetbench.memory import process_memory
before = process_memory(os.getpid(), "probe").rss_mb
block = np.ones(64 * 2**20 // 8)            # 64 MB, every page written
after = process_memory(os.getpid(), "probe").rss_mb
print(before, after, block.size)
"""


def test_a_fresh_process_grows_by_what_it_allocates():
    """In a new process (a long-lived test worker reuses pages it freed before, so its RSS need not
    move): 64 MB written show as at least 50 MB more resident."""
    done = subprocess.run([sys.executable, "-c", GROWTH_PROBE], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    before_mb, after_mb, _ = (float(x) for x in done.stdout.split())
    assert after_mb - before_mb > 50.0, (before_mb, after_mb)


def test_a_process_that_is_gone_has_no_figures():
    child = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    assert process_memory(int(child.stdout), "gone") is None


def test_the_tree_sample_holds_this_process():
    by_role = sample_memory(os.getpid())
    assert sum(len(v) for v in by_role.values()) >= 1, by_role


def _mem(role: str, rss_mb: float) -> ProcessMemory:
    return ProcessMemory(role, rss_mb, rss_mb + 5.0, rss_mb * 0.6)


def test_the_worst_pair_adds_the_largest_simulator_and_the_largest_autopilot():
    by_role = {"sitl run": [_mem("sitl run", 60.0), _mem("sitl run", 70.0)],
               "autopilot run": [_mem("autopilot run", 75.0), _mem("autopilot run", 65.0)],
               "sitl record": [_mem("sitl record", 500.0)]}
    assert worst_pair_rss_mb(by_role) == 145.0
    ok, text = memory_verdict(by_role)
    assert ok and "145.0 MB" in text, text
    by_role["autopilot run"].append(_mem("autopilot run", PAIR_RSS_LIMIT_MB))
    ok, text = memory_verdict(by_role)
    assert not ok and "220.0 MB" in text, text
    lines = "\n".join(memory_lines(by_role))
    assert "one simulator / autopilot pair: RSS at most 220.0" in lines, lines


def test_no_pair_is_a_failed_verdict_not_an_exception():
    ok, text = memory_verdict({"sitl run": [_mem("sitl run", 60.0)]})
    assert not ok and "no simulator / autopilot pair" in text
    assert worst_pair_rss_mb({}) is None
    assert math.isnan(ProcessMemory("x", 1.0, 1.0, math.nan).pss_mb)
