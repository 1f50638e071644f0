"""`sitl monitor --json` snapshots as they arrive, read on a thread."""
from __future__ import annotations

import json
import subprocess
import threading
import time

MONITOR_REFRESH_S = 0.25      # wall s between the monitor's snapshots (its default)


class MonitorWatch:
    """`sitl monitor --json` lines, each with its arrival time (monotonic s and unix s), on a
    thread."""

    def __init__(self, proc: subprocess.Popen):
        self.proc = proc
        self.snapshots: list[tuple[float, float, dict]] = []
        self.bad_lines = 0
        self.first = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                snapshot = json.loads(line)
            except ValueError:
                self.bad_lines += 1
                continue
            self.snapshots.append((time.monotonic(), time.time(), snapshot))
            self.first.set()

    def between(self, t0_s: float, t1_s: float) -> list[tuple[float, dict]]:
        """(unix s of arrival, snapshot) of the snapshots that arrived within t0_s..t1_s (monotonic)."""
        return [(wall, s) for t, wall, s in list(self.snapshots) if t0_s <= t <= t1_s]


def newest_age_s(snapshot: dict) -> float | None:
    """Age of the freshest sample of any vehicle in a snapshot (wall s); None if it has none."""
    ages = [age for v in snapshot["vehicles"] for age in v["age_s"].values() if age is not None]
    return min(ages) if ages else None
