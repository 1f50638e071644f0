"""One measured run on a started stack: the recorder and the monitor for --duration wall
seconds, the CPU window over the same interval and, with --bridge-load, the MAVLink keys
counted in process."""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from fleet.stack import Stack

from .children import sitl_command, stop_process, wait_for_line
from .cpu import CpuWindow
from .key_counter import KeyCounter, kinds_of_counts
from .key_kinds import UNRECORDED_KEYS
from .memory import ProcessMemory, sample_memory
from .monitor_watch import MONITOR_REFRESH_S, MonitorWatch
from .recording_figures import RecordingFigures, analyse_recording

START_WAIT_S = 30.0           # wall s for the recorder and the monitor to start
STOP_WAIT_S = 30.0            # wall s for the recorder to write its summary after SIGINT
PROGRESS_S = 10.0             # wall s between progress lines


@dataclass
class Run:
    recording: RecordingFigures
    recorder_exit: int
    recorder_summary: list[str]
    snapshots: list[tuple[float, dict]]   # (unix s of arrival, monitor snapshot)
    monitor_wall_s: float
    cpu: CpuWindow
    unrecorded: dict[str, dict[int, float]] = field(default_factory=dict)  # kind -> instance -> Hz
    step_costs: dict[str, dict[str, float]] = field(default_factory=dict)  # process -> figure -> us
    memory: dict[str, list[ProcessMemory]] = field(default_factory=dict)   # role -> at the window's end


def measure(stack: Stack, args, out: Path) -> Run:
    endpoint = stack.config.zenoh_endpoint
    recorder = sitl_command(out.with_suffix(".record.log"), "record", "--out", str(out),
                            "--zenoh-connect", endpoint)
    monitor = sitl_command(out.with_suffix(".monitor.log"), "monitor", "--zenoh-connect", endpoint, "--json",
                           "--refresh", str(MONITOR_REFRESH_S))
    try:
        wait_for_line(recorder, r"sitl record: recording ", START_WAIT_S)
        watch = MonitorWatch(monitor)
        if not watch.first.wait(START_WAIT_S):
            raise RuntimeError(f"no monitor snapshot within {START_WAIT_S:g} s")
        counter = KeyCounter(stack.session, UNRECORDED_KEYS) if args.bridge_load else None
        cpu = CpuWindow(os.getpid())
        if counter is not None:
            counter.take()
        cpu.start()
        t0_s = time.monotonic()
        while (left_s := t0_s + args.duration - time.monotonic()) > 0:
            time.sleep(min(left_s, PROGRESS_S))
            stack.raise_if_child_died()
            print(f"  {time.monotonic() - t0_s:5.1f} s of {args.duration:g} s", flush=True)
        cpu.stop()
        memory = sample_memory(os.getpid())
        t1_s = time.monotonic()
        unrecorded = {}
        if counter is not None:
            unrecorded = kinds_of_counts(counter.take(), t1_s - t0_s)
            counter.close()
    finally:
        stop_process(monitor, STOP_WAIT_S)
        rest = stop_process(recorder, STOP_WAIT_S)
    summary = [line for line in rest.splitlines() if "received;" in line or line.startswith("  ")]
    return Run(recording=analyse_recording(out), recorder_exit=recorder.returncode,
               recorder_summary=summary, snapshots=watch.between(t0_s, t1_s),
               monitor_wall_s=t1_s - t0_s, cpu=cpu, unrecorded=unrecorded, memory=memory)
