"""The step-costs line `sitl run` and `autopilot run` log when they stop: one JSON object with
what a step of their loop cost over the process's whole life, for the benchmarks
(bench/fleetbench/step_costs.py reads it back). The human exit lines stay as they are.

    {"kind": "step_costs", "process": "sitl", "instance": 0, "steps": 2500,
     "per_step_us": {"sensors": 52.3, "send": 111.2, ...}}
    {"kind": "step_costs", "process": "autopilot", "instance": 0, "iterations": 2500,
     "mean_us": {"on_sensor": 62.0, ..., "total": 253.6}, "max_total_us": 31828.0,
     "cpu_us_per_iteration": 325.1}

Times are wall microseconds per 4 ms sensor step (one autopilot iteration answers one step);
cpu_us_per_iteration is the autopilot's process CPU time (all threads). A figure that is not a
finite number is written as null.
"""

from __future__ import annotations

import json
import math

STEP_COSTS_KIND = "step_costs"
SITL_PROCESS = "sitl"
AUTOPILOT_PROCESS = "autopilot"
US_DECIMALS = 3     # microsecond figures are rounded to the nanosecond


def sitl_step_costs_line(instance: int, steps: int, per_step_us: dict[str, float]) -> str:
    """The simulator's line: steps run and the wall us per step of each phase."""
    return _line(SITL_PROCESS, instance, {"steps": steps, "per_step_us": _rounded_all(per_step_us)})


def autopilot_step_costs_line(instance: int, iterations: int, mean_us: dict[str, float],
                              max_total_us: float, cpu_us_per_iteration: float) -> str:
    """The autopilot's line: iterations run, mean wall us per stage (and their total), the
    longest iteration and the process CPU per iteration, in us."""
    return _line(AUTOPILOT_PROCESS, instance, {
        "iterations": iterations, "mean_us": _rounded_all(mean_us),
        "max_total_us": _rounded(max_total_us), "cpu_us_per_iteration": _rounded(cpu_us_per_iteration)})


def _line(process: str, instance: int, figures: dict) -> str:
    return json.dumps({"kind": STEP_COSTS_KIND, "process": process, "instance": instance, **figures},
                      allow_nan=False)


def _rounded(value_us: float) -> float | None:
    value_us = float(value_us)
    return round(value_us, US_DECIMALS) if math.isfinite(value_us) else None


def _rounded_all(values_us: dict[str, float]) -> dict[str, float | None]:
    return {name: _rounded(value) for name, value in values_us.items()}
