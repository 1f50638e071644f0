"""The real `sitl run --speed 0` and `autopilot run` in lockstep, stopped with SIGTERM: each logs
one step-costs JSON line at exit (contract/step_costs.py) that says what its human exit
line says, with figures that fit the run's steps and wall time."""
from __future__ import annotations

import os
import re
import time

from autopilot_process import Processes, free_port, mavlink_port_args

LOCKSTEP_S = 2.0              # wall s of lockstep before the stop
HUMAN_DECIMAL_US = 0.05 + 1e-3  # the human lines print .1f, the JSON line 3 decimals
CORES = os.cpu_count() or 1


def human_pairs(text: str) -> dict[str, float]:
    return {k: float(v) for k, v in (item.split("=") for item in text.split())}


def sitl_human_figures(summary: str) -> tuple[int, float, dict[str, float]]:
    """(steps, wall s, per_step_us) of `sitl stopped: ... steps=N wall=W s ... per_step_us: ...`."""
    match = re.search(r" steps=(\d+) wall=([\d.]+) s .* per_step_us: ((?:\w+=[\d.]+ ?)+)", summary)
    assert match, summary
    return int(match[1]), float(match[2]), human_pairs(match[3])


def autopilot_human_figures(summary: str) -> tuple[int, dict[str, float], float, float]:
    """(iterations, mean_us, max_total_us, cpu_us_per_iteration) of the loop part of
    `autopilot stopped: ... loop: iterations=N mean_us: ... max_total_us=M cpu_us_per_iteration=C`."""
    match = re.search(r"loop: iterations=(\d+) mean_us: ((?:\w+=[\d.]+ ?)+)max_total_us=(\d+) "
                      r"cpu_us_per_iteration=([\d.]+)", summary)
    assert match, summary
    return int(match[1]), human_pairs(match[2]), float(match[3]), float(match[4])


def assert_same_as_human(json_us: dict[str, float], human_us: dict[str, float], what: str) -> None:
    assert list(json_us) == list(human_us), f"{what}: JSON {json_us} vs human {human_us}"
    off = {k: (json_us[k], human_us[k]) for k in human_us if abs(json_us[k] - human_us[k]) > HUMAN_DECIMAL_US}
    assert not off, f"{what}: JSON and human line differ (JSON, human): {off}"


def test_sitl_and_autopilot_log_their_step_costs_line_at_exit():
    hil = free_port()
    with Processes() as procs:
        sim = procs.sitl("--speed", "0", "--no-zenoh", "--hil-port", str(hil))
        ap = procs.autopilot("--hil", f"udp:127.0.0.1:{hil}", "--no-zenoh", *mavlink_port_args())
        sim.wait_for_line(r"first actuator message .*: lockstep", 30.0)
        time.sleep(LOCKSTEP_S)
        assert sim.stop() == 0, sim.text()           # SIGTERM
        assert ap.stop() == 0, ap.text()
        sim_summary = sim.wait_for_line(r"sitl stopped:", 5.0)
        ap_summary = ap.wait_for_line(r"autopilot stopped:", 5.0)
        sim_costs, ap_costs = sim.step_costs(), ap.step_costs()
    print(f"sitl: {sim_costs}\nautopilot: {ap_costs}")

    steps, wall_s, per_step_us = sitl_human_figures(sim_summary)
    assert (sim_costs["process"], sim_costs["instance"], sim_costs["steps"]) == ("sitl", 0, steps), sim_costs
    assert steps > 512, f"only {steps} steps in {LOCKSTEP_S} s unthrottled: {sim_summary}"
    assert_same_as_human(sim_costs["per_step_us"], per_step_us, "sitl per_step_us")
    phases = sim_costs["per_step_us"]
    assert all(phases[k] > 0 for k in ("sensors", "send", "wait", "physics")), phases
    # the phases are disjoint parts of the run's wall time (printed to 10 ms)
    timed_s = sum(phases.values()) * steps * 1e-6
    assert timed_s <= wall_s + 0.005, f"{timed_s:.3f} s of timed phases in a {wall_s} s run: {phases}"
    wall_per_step_us = wall_s / steps * 1e6

    iterations, mean_us, max_total_us, cpu_us = autopilot_human_figures(ap_summary)
    assert (ap_costs["process"], ap_costs["instance"], ap_costs["iterations"]) == ("autopilot", 0, iterations)
    assert abs(iterations - steps) <= 3, f"autopilot iterations {iterations} vs sim steps {steps}"
    assert_same_as_human(ap_costs["mean_us"], mean_us, "autopilot mean_us")
    stages = {k: v for k, v in ap_costs["mean_us"].items() if k != "total"}
    assert abs(sum(stages.values()) - ap_costs["mean_us"]["total"]) <= 1e-2, ap_costs
    assert 0 < ap_costs["mean_us"]["total"] <= ap_costs["max_total_us"], ap_costs
    assert abs(ap_costs["max_total_us"] - max_total_us) <= 0.5 + 1e-3, (ap_costs, max_total_us)
    assert abs(ap_costs["cpu_us_per_iteration"] - cpu_us) <= HUMAN_DECIMAL_US, (ap_costs, cpu_us)
    # CPU of all its threads per iteration: more than nothing, less than every core for the
    # whole of a step (x1.5: its iterations and the sim's wall time are not timed alike)
    assert 0 < ap_costs["cpu_us_per_iteration"] < CORES * wall_per_step_us * 1.5, \
        f"{ap_costs['cpu_us_per_iteration']} us CPU per iteration, {wall_per_step_us:.0f} us wall per step"
