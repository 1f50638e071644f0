"""Memory of the bench's processes from /proc, by role: resident set (VmRSS), its peak (VmHWM)
and the proportional set (Pss of smaps_rollup: each shared page counted as a share among the
processes mapping it, so that N pairs sharing numba, numpy and zenoh are not counted N times)."""
from __future__ import annotations

import statistics
from dataclasses import dataclass
from pathlib import Path

from .cpu import process_tree, role_of

PAIR_ROLES = ("sitl run", "autopilot run")   # one simulator / autopilot pair: one vehicle
PAIR_RSS_LIMIT_MB = 150.0                     # project target: resident memory of one pair


@dataclass(frozen=True)
class ProcessMemory:
    role: str
    rss_mb: float        # resident now, MB (2^20 bytes)
    peak_rss_mb: float   # highest resident so far, MB
    pss_mb: float        # proportional share of the resident pages, MB (NaN: not readable)


def _kb_field(text: str, name: str) -> float | None:
    for line in text.splitlines():
        if line.startswith(name + ":"):
            return float(line.split()[1])
    return None


def process_memory(pid: int, role: str) -> ProcessMemory | None:
    """What /proc says of pid's memory now; None if it is gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    rss_kb, peak_kb = _kb_field(status, "VmRSS"), _kb_field(status, "VmHWM")
    if rss_kb is None or peak_kb is None:      # a zombie has no memory fields
        return None
    try:
        pss_kb = _kb_field(Path(f"/proc/{pid}/smaps_rollup").read_text(), "Pss")
    except OSError:
        pss_kb = None
    return ProcessMemory(role, rss_kb / 1024, peak_kb / 1024, float("nan") if pss_kb is None else pss_kb / 1024)


def sample_memory(root_pid: int) -> dict[str, list[ProcessMemory]]:
    """role -> the memory of each live process of that role in root_pid's tree."""
    by_role: dict[str, list[ProcessMemory]] = {}
    for pid in process_tree(root_pid):
        sample = process_memory(pid, role_of(pid, root_pid))
        if sample is not None:
            by_role.setdefault(sample.role, []).append(sample)
    return by_role


def worst_pair_rss_mb(by_role: dict[str, list[ProcessMemory]]) -> float | None:
    """The largest simulator's RSS plus the largest autopilot's (MB): no pair is bigger; None if
    either role has no process."""
    worst = [max((m.rss_mb for m in by_role.get(role, [])), default=None) for role in PAIR_ROLES]
    return None if None in worst else sum(worst)


def memory_lines(by_role: dict[str, list[ProcessMemory]]) -> list[str]:
    lines = ["memory at the end of the run (MB; PSS shares the pages the processes have in common):"]
    for role, samples in sorted(by_role.items()):
        rss = [m.rss_mb for m in samples]
        pss = [m.pss_mb for m in samples]
        lines.append(f"  {role:<26} {len(samples):2d} processes  RSS median {statistics.median(rss):6.1f} "
                     f"max {max(rss):6.1f} (peak {max(m.peak_rss_mb for m in samples):6.1f})  "
                     f"PSS median {statistics.median(pss):6.1f}")
    pair = worst_pair_rss_mb(by_role)
    if pair is not None:
        pss_pair = sum(statistics.median([m.pss_mb for m in by_role[role]]) for role in PAIR_ROLES)
        lines.append(f"  one simulator / autopilot pair: RSS at most {pair:.1f}, PSS median {pss_pair:.1f}")
    return lines


def memory_verdict(by_role: dict[str, list[ProcessMemory]]) -> tuple[bool, str]:
    pair = worst_pair_rss_mb(by_role)
    if pair is None:
        return False, "memory per pair: no simulator / autopilot pair found"
    return (pair < PAIR_RSS_LIMIT_MB,
            f"memory per simulator / autopilot pair: RSS at most {pair:.1f} MB (< {PAIR_RSS_LIMIT_MB:g} MB)")
