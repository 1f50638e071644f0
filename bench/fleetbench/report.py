"""The printed report: rate table, totals, the monitor's view, CPU, per-step costs, verdicts."""
from __future__ import annotations

import os
import statistics

from .cpu import CpuWindow
from .key_kinds import MONITORED_KINDS, NOMINAL_HZ, UNRECORDED_KEYS
from .measure import Run
from .memory import memory_lines
from .monitor_watch import MONITOR_REFRESH_S, newest_age_s
from .verdicts import monitor_share, verdicts


def spread(values: list[float]) -> tuple[float, float, float]:
    return min(values), statistics.median(values), max(values)


def rate_table(run: Run, args) -> list[str]:
    lines = [f"{'key kind':<22} {'nominal':>9} {'min':>7} {'median':>7} {'max':>7}  {'vehicles':>8}"
             f" {'samples':>8} {'dropped':>7}   (Hz per vehicle, wall time)"]
    for kind in sorted(run.recording.kinds):
        figures = run.recording.kinds[kind]
        low, mid, high = spread(list(figures.rates_hz.values()))
        nominal = NOMINAL_HZ.get(kind)
        nominal_text = f"{nominal * args.speed:9.1f}" if nominal else f"{'events':>9}"
        restarts = f", {figures.seq_restarts} seq restarts" if figures.seq_restarts else ""
        lines.append(f"{kind:<22} {nominal_text} {low:7.1f} {mid:7.1f} {high:7.1f}  "
                     f"{len(figures.rates_hz):8d} {figures.samples:8d} {figures.dropped:7d}{restarts}")
    for key, count in sorted(run.recording.other_keys.items()):
        lines.append(f"{key:<22} (other key) {count} samples")
    for kind, rates in sorted(run.unrecorded.items()):
        low, mid, high = spread(list(rates.values()))
        lines.append(f"{kind:<22} {'per frame':>9} {low:7.1f} {mid:7.1f} {high:7.1f}  {len(rates):8d}"
                     f" {round(sum(rates.values()) * run.monitor_wall_s):8d}       -   (not recorded: "
                     "counted by the bench)")
    return lines


def total_lines(run: Run, args) -> list[str]:
    figures = run.recording
    unrecorded_hz = sum(sum(rates.values()) for rates in run.unrecorded.values())
    recorded_hz = figures.total_samples / max(figures.span_s, 1e-9)
    lines = [f"total: {figures.total_samples} messages recorded in {figures.span_s:.1f} s = {recorded_hz:.0f} "
             f"messages/s (malformed {figures.malformed})"
             + (f"; with {UNRECORDED_KEYS} {recorded_hz + unrecorded_hz:.0f} messages/s" if args.bridge_load else "")]
    factors = list(figures.real_time_factor.values())
    if factors:
        low, mid, high = spread(factors)
        lines.append(f"real-time factor (truth time_usec / wall): min {low:.3f}  median {mid:.3f}  max {high:.3f}")
    return lines


def monitor_lines(run: Run) -> list[str]:
    if len(run.snapshots) < 2:
        return ["monitor: fewer than 2 snapshots during the run"]
    last = run.snapshots[-1][1]
    ages = [a for a in (newest_age_s(s) for _, s in run.snapshots) if a is not None]
    ingested, recorded = monitor_share(run)
    lines = [f"monitor: {len(last['vehicles'])} vehicles seen; {len(run.snapshots)} snapshots in "
             f"{run.monitor_wall_s:.1f} s = {len(run.snapshots) / run.monitor_wall_s:.2f} Hz "
             f"(asked {1 / MONITOR_REFRESH_S:g} Hz); ingested {ingested} samples while the "
             f"recorder got {recorded} ({ingested / max(recorded, 1) * 100:.1f} %)"]
    if ages:
        lines.append(f"  newest sample age: median {statistics.median(ages) * 1e3:.1f} ms, "
                     f"max {max(ages) * 1e3:.1f} ms over the snapshots")
    for kind in MONITORED_KINDS:
        rates = [v["rates_hz"].get(kind) or 0.0 for v in last["vehicles"]]
        if rates:
            low, mid, high = spread(rates)
            lines.append(f"  {kind:<20} min {low:6.1f}  median {mid:6.1f}  max {high:6.1f} Hz "
                         "(last snapshot, its 3 s window)")
    stale = sorted({f"{v['instance']}:{s}" for v in last["vehicles"] for s in v["stale"]})
    lines.append(f"  stale sources in the last snapshot: {', '.join(stale) or 'none'}")
    return lines


def cpu_lines(cpu: CpuWindow) -> list[str]:
    cores = os.cpu_count() or 1
    lines = [f"CPU over {cpu.wall_s:.1f} s: this tree {cpu.tree_cores:.2f} cores "
             f"({cpu.tree_cores / cores * 100:.0f} % of {cores}); whole machine busy "
             f"{cpu.machine_busy_cores:.2f} cores, {max(cpu.machine_busy_cores - cpu.tree_cores, 0):.2f} "
             "of them outside this tree"]
    for role, shares in sorted(cpu.by_role.items(), key=lambda item: -sum(item[1])):
        each = f", {statistics.mean(shares) * 100:.1f} % each" if len(shares) > 1 else ""
        waits = cpu.wait_by_role.get(role, [0.0])
        lines.append(f"  {role:<26} {len(shares):2d} processes {sum(shares) * 100:6.1f} % of a core{each}; "
                     f"main thread waiting for a CPU {statistics.mean(waits) * 100:.1f} % of the time")
    return lines


def step_cost_lines(costs: dict[str, dict[str, float]]) -> list[str]:
    """costs: process -> figure -> us per sensor step (bench/fleetbench/step_costs.py)."""
    lines = []
    for process, figures in costs.items():
        parts = " ".join(f"{k}={v:.0f}" for k, v in figures.items())
        lines.append(f"  {process + ' run':<14} us per sensor step (mean of the vehicles' exit logs): {parts}")
    return ["per-step costs logged on exit:"] + lines if lines else []


def report(run: Run, args) -> bool:
    """Print everything; True when every target passed."""
    print(f"\nfleet load: {args.vehicles} vehicles, --speed {args.speed:g}, {run.monitor_wall_s:.1f} s")
    for line in (rate_table(run, args) + total_lines(run, args) + monitor_lines(run) + cpu_lines(run.cpu)
                 + step_cost_lines(run.step_costs) + memory_lines(run.memory)):
        print(line)
    print("recorder: " + ("\n  ".join(run.recorder_summary[:1]) or f"exit {run.recorder_exit}"))
    results = verdicts(run, args)
    for ok, text in results:
        print(f"{'PASS' if ok else 'FAIL'}  {text}")
    return all(ok for ok, _ in results)
