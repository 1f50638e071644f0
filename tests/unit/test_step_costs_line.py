"""The step-costs JSON line the processes log at exit (contract/step_costs.py) and the
bench's reader of it (bench/fleetbench/step_costs.py): the same figures back, every other
line ignored, the last well-formed line taken."""
from __future__ import annotations

import json

import pytest

from autopilot.loop_stats import STAGES, LoopStats
from bench.fleetbench.step_costs import fleet_step_costs, figures_us, last_step_costs, step_costs_records
from contract.step_costs import STEP_COSTS_KIND, sitl_step_costs_line
from sitl.lockstep import StepTimes

ROUNDING_US = 5e-4          # the line keeps 3 decimals of a microsecond
LOG_PREFIX = "12:34:56.789 sitl.commands.run INFO: "   # contract.cli_support.LOG_FORMAT


def sitl_times(sensors_s: float, send_s: float, wait_s: float, physics_s: float) -> StepTimes:
    times = StepTimes()
    times.sensors, times.send, times.wait, times.physics = sensors_s, send_s, wait_s, physics_s
    times.telemetry, times.pace = 0.01, 0.5
    return times


def sitl_line(instance: int, steps: int, sensors_s: float = 0.05) -> str:
    return sitl_times(sensors_s, 0.11, 1.9, 0.028).step_costs_line(steps, instance)


def loop_stats(iterations: int) -> LoopStats:
    """LoopStats of `iterations` iterations of known stage times (s); the last one is the longest."""
    stats = LoopStats()
    for k in range(iterations):
        slow = 0.004 if k == iterations - 1 else 0.0
        stats.add(60e-6, 13e-6, 17e-6 + slow, 25e-6, 150e-6)
        stats.mark(4000 * (k + 1))
    return stats


def assert_close_us(got: dict[str, float], want: dict[str, float]) -> None:
    assert set(got) == set(want), f"figures {sorted(got)} != {sorted(want)}"
    off = {name: got[name] - want[name] for name in want if abs(got[name] - want[name]) > ROUNDING_US}
    assert not off, f"read back {got}\nwritten   {want}\noff by {off} us"


def test_the_sitl_line_reads_back_with_the_same_figures():
    times = sitl_times(0.0523, 0.1112, 1.929, 0.0281)
    steps = 1000
    line = times.step_costs_line(steps, 3)
    assert json.loads(line)["kind"] == STEP_COSTS_KIND, line
    for text in (line, LOG_PREFIX + line):       # bare, and as the log writes it
        records = step_costs_records(text)
        assert len(records) == 1, f"{records} from {text!r}"
        record = records[0]
        assert (record["process"], record["instance"], record["steps"]) == ("sitl", 3, steps), record
        assert_close_us(record["per_step_us"], times.per_step_us(steps))
    assert abs(record["per_step_us"]["sensors"] - 52.3) <= ROUNDING_US, record   # 0.0523 s / 1000 steps


def test_the_autopilot_line_reads_back_with_the_same_figures():
    stats = loop_stats(600)
    line = stats.step_costs_line(7)
    record = last_step_costs("12:34:56.789 autopilot.cli INFO: " + line, "autopilot", 7)
    assert record is not None, line
    assert record["iterations"] == 600, record
    assert list(record["mean_us"]) == [*STAGES, "total"], record
    assert_close_us(record["mean_us"], stats.mean_us())
    # stage means of 60, 13, 17 (+ 4000 once in 600), 25, 150 us
    assert abs(record["mean_us"]["total"] - (265 + 4000 / 600)) <= 1e-2, record
    assert abs(record["max_total_us"] - 4265) <= 1e-2, record
    assert abs(record["cpu_us_per_iteration"] - stats.cpu_us_per_iteration()) <= ROUNDING_US, record
    flat = figures_us(record)
    assert flat["cpu_per_iteration"] == record["cpu_us_per_iteration"] and flat["poll"] == record["mean_us"]["poll"], flat


def test_a_non_finite_figure_is_written_as_null_and_the_line_is_not_taken():
    line = sitl_step_costs_line(0, 10, {"sensors": float("nan"), "send": 1.0})
    assert json.loads(line)["per_step_us"]["sensors"] is None, line
    assert step_costs_records(line) == [], line


def garbage_lines() -> list[str]:
    good = json.loads(sitl_line(0, 10))
    return [
        "",
        "\x00\xff\ufffd{{{ not json at all }",
        "12:00:00.000 sitl.commands.run INFO: sitl stopped: sim t=0.04 s steps=10 per_step_us: sensors=50.0",
        "12:00:00.001 autopilot.cli INFO: autopilot stopped: hil_counters={'frames': 3} loop: iterations=9",
        sitl_line(0, 99)[:-7],                                         # truncated
        sitl_line(0, 99) + " trailing words",
        json.dumps({**good, "kind": "other"}),
        json.dumps({**good, "process": "gcs"}),
        json.dumps([good]),
        json.dumps({**good, "steps": "many"}),
        json.dumps({**good, "steps": True}),
        json.dumps({**good, "steps": -1}),
        json.dumps({**good, "instance": 1.5}),
        json.dumps({**good, "per_step_us": {}}),
        json.dumps({**good, "per_step_us": {"sensors": "52.3"}}),
        json.dumps({**good, "per_step_us": {"sensors": float("inf")}}),   # Infinity: Python's json reads it
        json.dumps({k: v for k, v in good.items() if k != "steps"}),
        json.dumps({**json.loads(loop_stats(3).step_costs_line(0)), "cpu_us_per_iteration": None}),
        '{"a":' * 100_000,                                             # nested beyond the parser's depth
    ]


@pytest.mark.parametrize("line", garbage_lines(), ids=range(len(garbage_lines())))
def test_a_line_that_is_not_a_well_formed_step_costs_object_is_skipped(line):
    assert step_costs_records(line) == [], f"taken from {line[:200]!r}"


def test_the_last_well_formed_line_is_taken_among_garbage():
    text = "\n".join([sitl_line(0, 10), *garbage_lines(), sitl_line(0, 20), loop_stats(5).step_costs_line(0),
                      *garbage_lines()])
    steps = [r["steps"] for r in step_costs_records(text) if r["process"] == "sitl"]
    assert steps == [10, 20], steps
    record = last_step_costs(text, "sitl")
    assert record is not None and record["steps"] == 20, record
    assert last_step_costs(text, "sitl", instance=1) is None
    assert last_step_costs(text, "autopilot")["iterations"] == 5


def test_fleet_step_costs_is_the_mean_of_each_vehicles_last_line(tmp_path):
    (tmp_path / "sitl0.log").write_text("\n".join([sitl_line(0, 100, sensors_s=9.0),     # an earlier run
                                                   sitl_line(0, 1000, sensors_s=0.040), "garbage"]))
    (tmp_path / "sitl1.log").write_text("\n".join([sitl_line(1, 1000, sensors_s=0.060),
                                                   sitl_line(5, 1000, sensors_s=9.0)]))  # another instance
    (tmp_path / "autopilot0.log").write_text(loop_stats(600).step_costs_line(0))
    (tmp_path / "autopilot1.log").write_bytes(b"\xff\xfe not a log \x00\n{\"kind\": \"step_costs\"")
    # no sitl2.log, no autopilot2.log: vehicle 2 left out
    costs = fleet_step_costs(tmp_path, range(3))
    assert set(costs) == {"sitl", "autopilot"}, costs
    assert abs(costs["sitl"]["sensors"] - 50.0) <= ROUNDING_US, costs     # (40 + 60) / 2 us per step
    assert abs(costs["sitl"]["physics"] - 28.0) <= ROUNDING_US, costs
    assert abs(costs["autopilot"]["poll"] - 150.0) <= ROUNDING_US, costs  # vehicle 0 alone
    assert "cpu_per_iteration" in costs["autopilot"], costs


def test_fleet_step_costs_of_logs_without_lines_is_empty(tmp_path):
    (tmp_path / "sitl0.log").write_text("sitl stopped: steps=3 per_step_us: sensors=1.0\n")
    assert fleet_step_costs(tmp_path, range(2)) == {}
