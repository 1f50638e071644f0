"""Reads the step-costs JSON lines `sitl run` and `autopilot run` log as they stop
(contract/step_costs.py writes them): from any log text, ignoring every other line, and
per fleet as the mean over the vehicles' log files."""
from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from contract.step_costs import AUTOPILOT_PROCESS, SITL_PROCESS, STEP_COSTS_KIND

# per process: its count field and the fields holding {name: us}, and single us figures
COUNT_FIELD = {SITL_PROCESS: "steps", AUTOPILOT_PROCESS: "iterations"}
TABLE_FIELDS = {SITL_PROCESS: ("per_step_us",), AUTOPILOT_PROCESS: ("mean_us",)}
NUMBER_FIELDS = {SITL_PROCESS: (), AUTOPILOT_PROCESS: ("max_total_us", "cpu_us_per_iteration")}
LOG_NAME = {SITL_PROCESS: "sitl{i}.log", AUTOPILOT_PROCESS: "autopilot{i}.log"}   # sitl/stack.py's


def step_costs_records(text: str) -> list[dict]:
    """Every well-formed step-costs object in text, in order. A line holds one when, from its
    first "{" on (after a log prefix, if any), it is exactly such a JSON object."""
    records = []
    for line in text.splitlines():
        record = _record_of_line(line)
        if record is not None:
            records.append(record)
    return records


def last_step_costs(text: str, process: str, instance: int | None = None) -> dict | None:
    """The last well-formed step-costs object of process (and instance, if given) in text."""
    for record in reversed(step_costs_records(text)):
        if record["process"] == process and instance in (None, record["instance"]):
            return record
    return None


def _record_of_line(line: str) -> dict | None:
    start = line.find("{")
    if start < 0:
        return None
    try:
        value = json.loads(line[start:])
    except (ValueError, RecursionError):    # not JSON, truncated, or nested beyond reason
        return None
    return value if _is_step_costs(value) else None


def _is_step_costs(value) -> bool:
    if not isinstance(value, dict) or value.get("kind") != STEP_COSTS_KIND:
        return False
    process = value.get("process")
    if process not in COUNT_FIELD:
        return False
    return (_is_count(value.get("instance")) and _is_count(value.get(COUNT_FIELD[process]))
            and all(_is_table_us(value.get(name)) for name in TABLE_FIELDS[process])
            and all(_is_number(value.get(name)) for name in NUMBER_FIELDS[process]))


def _is_count(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_table_us(value) -> bool:
    return isinstance(value, dict) and bool(value) and all(_is_number(v) for v in value.values())


def figures_us(record: dict) -> dict[str, float]:
    """The us-per-step figures of one record, flat: the simulator's phases; the autopilot's
    stages, their total and its CPU per iteration (as cpu_per_iteration)."""
    if record["process"] == SITL_PROCESS:
        return dict(record["per_step_us"])
    return {**record["mean_us"], "cpu_per_iteration": record["cpu_us_per_iteration"]}


def fleet_step_costs(log_dir: Path, instances) -> dict[str, dict[str, float]]:
    """process -> the mean over the vehicles of each figure (us per 4 ms sensor step, over each
    process's whole life, start-up included), from the last line of each vehicle's log; a
    vehicle without a readable log or a line is left out, a figure not every vehicle has too."""
    found: dict[str, list[dict[str, float]]] = {}
    for process, name in LOG_NAME.items():
        for i in instances:
            try:
                text = (log_dir / name.format(i=i)).read_text(errors="replace")
            except OSError:
                continue
            record = last_step_costs(text, process, i)
            if record is not None:
                found.setdefault(process, []).append(figures_us(record))
    return {process: _mean_by_name(rows) for process, rows in found.items()}


def _mean_by_name(rows: list[dict[str, float]]) -> dict[str, float]:
    names = [name for name in rows[0] if all(name in row for row in rows)]
    return {name: statistics.mean(row[name] for row in rows) for name in names}
