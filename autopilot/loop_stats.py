"""Per-iteration cost of the autopilot loop, by stage (wall time, microseconds)."""
from __future__ import annotations

import time

from contract.step_costs import autopilot_step_costs_line

STAGES = ("on_sensor", "commander", "control", "send", "poll")


class LoopStats:
    """Sums of the stage durations of each HIL_SENSOR iteration; summary() gives the means."""

    __slots__ = ("count", "sums_s", "max_total_s", "_first_wall_s", "_first_t_us", "_last_wall_s",
                 "_first_cpu_s", "_last_cpu_s", "_marks")

    def __init__(self) -> None:
        self.count = 0
        self.sums_s = [0.0] * len(STAGES)
        self.max_total_s = 0.0
        self._first_wall_s = 0.0
        self._first_t_us = -1
        self._last_wall_s = 0.0
        self._first_cpu_s = 0.0
        self._last_cpu_s = 0.0
        self._marks = 0

    def add(self, on_sensor_s: float, commander_s: float, control_s: float, send_s: float,
            poll_s: float) -> None:
        sums = self.sums_s
        sums[0] += on_sensor_s
        sums[1] += commander_s
        sums[2] += control_s
        sums[3] += send_s
        sums[4] += poll_s
        total = on_sensor_s + commander_s + control_s + send_s + poll_s
        if total > self.max_total_s:
            self.max_total_s = total
        self.count += 1

    def mark(self, t_us: int) -> None:
        """Note the flight time of an iteration (for the sim/wall ratio and the CPU per iteration)."""
        now = time.perf_counter()
        if self._first_t_us < 0:
            self._first_t_us = t_us
            self._first_wall_s = now
            self._first_cpu_s = time.process_time()
        self._last_wall_s = now
        self._marks += 1
        if self._marks % 256 == 0:          # process_time is a system call: sample it
            self._last_cpu_s = time.process_time()

    def cpu_us_per_iteration(self) -> float:
        """Process CPU time (all threads) per iteration between the first and a recent mark."""
        marks = (self._marks // 256) * 256 - 1
        if marks <= 0:
            return 0.0
        return (self._last_cpu_s - self._first_cpu_s) / marks * 1e6

    def mean_us(self) -> dict[str, float]:
        n = max(1, self.count)
        means = {name: s / n * 1e6 for name, s in zip(STAGES, self.sums_s)}
        means["total"] = sum(self.sums_s) / n * 1e6
        return means

    def real_time_factor(self, t_us: int) -> float:
        """Simulated seconds per wall second between the first and the last marked iteration."""
        wall = self._last_wall_s - self._first_wall_s
        if self._first_t_us < 0 or wall <= 0.0:
            return 0.0
        return (t_us - self._first_t_us) * 1e-6 / wall

    def summary(self, t_us: int) -> str:
        means = self.mean_us()
        parts = " ".join(f"{k}={v:.1f}" for k, v in means.items())
        return (f"iterations={self.count} mean_us: {parts} max_total_us={self.max_total_s * 1e6:.0f} "
                f"cpu_us_per_iteration={self.cpu_us_per_iteration():.1f} "
                f"sim/wall={self.real_time_factor(t_us):.1f}x")

    def step_costs_line(self, instance: int) -> str:
        """The JSON line logged at exit for the benchmarks (contract/step_costs.py)."""
        return autopilot_step_costs_line(instance, self.count, self.mean_us(), self.max_total_s * 1e6,
                                         self.cpu_us_per_iteration())
