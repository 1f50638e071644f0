"""Fleet load: a whole stack of --vehicles at --speed, recorded and monitored for --duration.

    python bench/fleet_load.py [--vehicles 10] [--speed 1] [--duration 60]

Starts the stack in this process (sitl.stack.Stack: the Zenoh router runs here, the simulators
and autopilots are children) on its own router endpoint and ports (PORT_OFFSET), then runs
`sitl record` (all keys) and `sitl monitor --json` as subprocesses for --duration wall seconds
and prints:
- per key kind (sitl/truth, autopilot/status, ... and any other key that appears) the message
  rate per vehicle, min / median / max over the vehicles, against the nominal rate (the
  publishers' own constants) times --speed, and the seq gaps (drops) in the recording;
- total messages per second;
- the monitor's view: vehicles seen, its refresh rate, the age of the newest sample, its rates;
- each simulator's real-time factor (sim time advanced / wall time, from truth time_usec);
- CPU use of the whole process tree by role, from /proc, and of the whole machine (so a
  machine loaded by something else shows);
- one PASS / FAIL line per target. Exit 0 when every target passes, 1 otherwise, 2 for bad
  options or a stack that does not start.
Not a test: figures for docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import bisect
import json
import math
import os
import queue
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from autopilot import telemetry as autopilot_telemetry  # noqa: E402
from contract.cli_support import positive_number  # noqa: E402
from sitl import lockstep as sitl_loop  # noqa: E402
from sitl.recording.reader import read_recording  # noqa: E402
from sitl.recording.sequence import SequenceTracker  # noqa: E402
from sitl.stack import MAX_VEHICLES, Stack, StackConfig, StackError, StackPorts  # noqa: E402
from sitl.zenoh_router import free_tcp_endpoint  # noqa: E402

PORT_OFFSET = 9300            # away from a default stack and from bench/demo_speed.py's 9000
MONITOR_REFRESH_S = 0.25      # wall s between the monitor's snapshots (its default)
RATE_TOLERANCE = 0.05         # relative: a vehicle keeps its rate within 5 % of nominal x speed
MONITOR_SHARE = 0.99          # of the samples the recorder got in the same wall interval
MONITOR_REFRESH_SHARE = 0.9   # of the requested snapshot rate
MAX_NEWEST_AGE_S = 0.5        # wall s: the monitor's freshest sample is never older than this
START_WAIT_S = 30.0           # wall s for the recorder and the monitor to start
STOP_WAIT_S = 30.0            # wall s for the recorder to write its summary after SIGINT
PROGRESS_S = 10.0             # wall s between progress lines
CLOCK_TICKS_PER_S = os.sysconf("SC_CLK_TCK")
US_PER_S = 1_000_000

# nominal rates in Hz of sim time, from the publishers' constants (source on each line)
NOMINAL_HZ = {
    "sitl/truth": US_PER_S / sitl_loop.TELEMETRY_INTERVAL_US,               # sitl/lockstep.py
    "sitl/status": US_PER_S / sitl_loop.STATUS_INTERVAL_US,                 # sitl/lockstep.py
    "autopilot/status": US_PER_S / autopilot_telemetry.STATUS_INTERVAL_US,  # autopilot/telemetry.py
    "autopilot/estimate": US_PER_S / autopilot_telemetry.STATE_INTERVAL_US,
    "autopilot/setpoint": US_PER_S / autopilot_telemetry.STATE_INTERVAL_US,
    "autopilot/actuators": US_PER_S / autopilot_telemetry.STATE_INTERVAL_US,
}
MONITORED_KINDS = ("sitl/truth", "autopilot/estimate", "autopilot/status")
UNRECORDED_KEYS = "mavlink/**"   # beyond `sitl record`'s default keys: counted here, in process
KEY_FORM = re.compile(r"^(?P<root>[^/]+)/(?P<instance>\d+)/(?P<leaf>[^/]+)$")


# ---- options --------------------------------------------------------------------------------
def vehicle_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 1 <= value <= MAX_VEHICLES:
        raise argparse.ArgumentTypeError(f"{value} is outside 1..{MAX_VEHICLES}")
    return value


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=vehicle_count, default=10)
    parser.add_argument("--speed", type=positive_number, default=1.0,
                        help="simulation speed (sim s per wall s, default %(default)g)")
    parser.add_argument("--duration", type=positive_number, default=60.0,
                        help="wall seconds recorded and monitored (default %(default)g)")
    parser.add_argument("--port-offset", type=int, default=PORT_OFFSET,
                        help="shift of every UDP port of the stack (default %(default)s)")
    parser.add_argument("--bridge-load", action="store_true",
                        help=f"also subscribe to {UNRECORDED_KEYS} in the bench and count it, as a `sitl bridge` "
                             "attached to every vehicle would (every MAVLink frame then crosses the router)")
    parser.add_argument("--keep", action="store_true",
                        help="keep the recording and the logs (their folder is printed)")
    return parser.parse_args(argv)


# ---- CPU from /proc ---------------------------------------------------------------------------
def _stat_fields(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[1].split()   # fields from 3 (state) on: index = field - 3


def process_tree(root_pid: int) -> list[int]:
    """root_pid and every live process below it."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _stat_fields(int(entry.name))
            if fields is not None:
                children.setdefault(int(fields[1]), []).append(int(entry.name))
    found, todo = [root_pid], [root_pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def role_of(pid: int, root_pid: int) -> str:
    if pid == root_pid:
        return "bench (router, launcher)"
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return "other"
    words = [w.decode(errors="replace") for w in argv]
    for module, command, role in (("sitl", "run", "sitl run"), ("autopilot", "run", "autopilot run"),
                                  ("sitl", "record", "sitl record"), ("sitl", "monitor", "sitl monitor")):
        if module in words and command in words[words.index(module):]:
            return role
    return "other"


def run_queue_wait_ns(pid: int) -> int:
    """Nanoseconds the main thread of pid (the loop of every process here) spent runnable but
    waiting for a CPU (/proc/PID/schedstat, second field)."""
    try:
        return int(Path(f"/proc/{pid}/schedstat").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return 0


@dataclass(frozen=True)
class ProcessSample:
    role: str
    cpu_ticks: int      # utime + stime, clock ticks
    wait_ns: int        # run-queue wait of its main thread


def sample_tree(root_pid: int) -> dict[int, ProcessSample]:
    """pid -> what /proc says of it now, for the whole tree."""
    samples = {}
    for pid in process_tree(root_pid):
        fields = _stat_fields(pid)
        if fields is not None:
            samples[pid] = ProcessSample(role_of(pid, root_pid), int(fields[11]) + int(fields[12]),
                                         run_queue_wait_ns(pid))
    return samples


def machine_idle_s() -> float:
    """Seconds all cores spent idle since boot (idle + iowait of /proc/stat). The idle figures
    are measured at each idle entry and exit, while the busy ones are sampled at timer ticks and
    miss short bursts (a lockstep loop's 250 Hz wake-ups), so busy time is taken as the rest."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return (values[3] + values[4]) / CLOCK_TICKS_PER_S


@dataclass
class CpuWindow:
    """CPU used and run-queue waits between start() and stop(), by role (processes alive at
    both ends); shares are of one core / of the wall time."""
    root_pid: int
    wall_s: float = 0.0
    by_role: dict[str, list[float]] = field(default_factory=dict)     # role -> CPU share per process
    wait_by_role: dict[str, list[float]] = field(default_factory=dict)  # role -> run-queue wait share
    machine_busy_cores: float = 0.0

    def start(self) -> None:
        self._t0 = time.monotonic()
        self._samples0 = sample_tree(self.root_pid)
        self._idle0_s = machine_idle_s()

    def stop(self) -> None:
        self.wall_s = time.monotonic() - self._t0
        samples1 = sample_tree(self.root_pid)
        idle_cores = (machine_idle_s() - self._idle0_s) / self.wall_s
        self.machine_busy_cores = max((os.cpu_count() or 1) - idle_cores, 0.0)
        for pid, now in samples1.items():
            before = self._samples0.get(pid)
            if before is None:
                continue
            used_s = (now.cpu_ticks - before.cpu_ticks) / CLOCK_TICKS_PER_S
            self.by_role.setdefault(now.role, []).append(used_s / self.wall_s)
            waited_s = (now.wait_ns - before.wait_ns) * 1e-9
            self.wait_by_role.setdefault(now.role, []).append(waited_s / self.wall_s)

    @property
    def tree_cores(self) -> float:
        return sum(sum(shares) for shares in self.by_role.values())


# ---- per-step costs the stack's processes log when they stop ----------------------------------
# `sitl run`: "sitl stopped: ... per_step_us: sensors=52.3 send=111.2 ... (on SIGTERM)"
SIM_STEP_COST = re.compile(r"sitl stopped: .*?per_step_us: ((?:\w+=[\d.]+ ?)+)")
# `autopilot run`: "loop: iterations=N mean_us: on_sensor=62.0 ... total=253.6 max_total_us=31828
#                   cpu_us_per_iteration=325.1"
AUTOPILOT_STEP_COST = re.compile(r"loop: iterations=\d+ mean_us: ((?:\w+=[\d.]+ ?)+)"
                                 r"max_total_us=\d+ cpu_us_per_iteration=([\d.]+)")


def _pairs(text: str) -> dict[str, float]:
    return {k: float(v) for k, v in (item.split("=") for item in text.split())}


def step_costs(log_dir: Path, vehicles: range) -> dict[str, dict[str, float]]:
    """Mean over the vehicles of each per-step figure the processes logged on exit (us per
    4 ms sensor step, over each process's whole life, start-up included)."""
    found: dict[str, list[dict[str, float]]] = {"sitl run": [], "autopilot run": []}
    for i in vehicles:
        for role, name, pattern in (("sitl run", f"sitl{i}.log", SIM_STEP_COST),
                                    ("autopilot run", f"autopilot{i}.log", AUTOPILOT_STEP_COST)):
            try:
                matches = pattern.findall((log_dir / name).read_text(errors="replace"))
            except OSError:
                continue
            if not matches:
                continue
            last = matches[-1]
            figures = _pairs(last if isinstance(last, str) else last[0])
            if not isinstance(last, str):
                figures["cpu_per_iteration"] = float(last[1])
            found[role].append(figures)
    return {role: {k: statistics.mean(f[k] for f in rows) for k in rows[0]}
            for role, rows in found.items() if rows}


# ---- the monitor ------------------------------------------------------------------------------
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
    ages = [age for v in snapshot["vehicles"] for age in v["age_s"].values() if age is not None]
    return min(ages) if ages else None


def spread(values: list[float]) -> tuple[float, float, float]:
    return min(values), statistics.median(values), max(values)


# ---- keys the recorder does not record by default ------------------------------------------
class KeyCounter:
    """Counts the samples of each key of a key expression on an open session (a callback that
    only counts, on Zenoh's thread)."""

    def __init__(self, session, expression: str):
        self.counts: dict[str, int] = {}
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(expression, self._on_sample)

    def _on_sample(self, sample) -> None:
        key = str(sample.key_expr)
        with self._lock:
            self.counts[key] = self.counts.get(key, 0) + 1

    def take(self) -> dict[str, int]:
        """The counts so far, reset to zero."""
        with self._lock:
            counts, self.counts = self.counts, {}
        return counts

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except Exception:   # the session may be closing already
            pass


def kinds_of_counts(counts: dict[str, int], wall_s: float) -> dict[str, dict[int, float]]:
    """{kind: {instance: Hz}} from per-key counts over wall_s."""
    kinds: dict[str, dict[int, float]] = {}
    for key, count in counts.items():
        match = KEY_FORM.match(key)
        if match:
            kinds.setdefault(f"{match['root']}/{match['leaf']}", {})[int(match["instance"])] = count / wall_s
    return kinds


# ---- the recording ----------------------------------------------------------------------------
@dataclass
class KindFigures:
    """One key kind over the vehicles: wall rate of each vehicle (Hz), samples, seq gaps."""
    rates_hz: dict[int, float] = field(default_factory=dict)
    samples: int = 0
    dropped: int = 0
    seq_restarts: int = 0


@dataclass
class RecordingFigures:
    kinds: dict[str, KindFigures]
    other_keys: dict[str, int]           # keys not of the {root}/{i}/{leaf} form: samples
    total_samples: int
    span_s: float
    real_time_factor: dict[int, float]   # instance -> sim s per wall s (truth time_usec)
    malformed: int
    recv_wall_s: list[float]             # every sample's receive time (unix s), sorted

    def samples_between(self, t0_wall_s: float, t1_wall_s: float) -> int:
        return bisect.bisect_right(self.recv_wall_s, t1_wall_s) - bisect.bisect_left(self.recv_wall_s, t0_wall_s)


def _rate_hz(times_s: list[float]) -> float:
    """Samples per second over a key's own span (start-up of the recorder excluded)."""
    if len(times_s) < 2 or times_s[-1] <= times_s[0]:
        return 0.0
    return (len(times_s) - 1) / (times_s[-1] - times_s[0])


def real_time_factors(recording) -> dict[int, float]:
    factors = {}
    for key in recording.keys():
        match = KEY_FORM.match(key)
        if not match or f"{match['root']}/{match['leaf']}" != "sitl/truth":
            continue
        rows = [(s["recv_wall_s"], s["payload"]["time_usec"]) for s in recording.samples
                if s["key"] == key and isinstance(s["payload"], dict) and "time_usec" in s["payload"]]
        if len(rows) >= 2 and rows[-1][0] > rows[0][0]:
            factors[int(match["instance"])] = ((rows[-1][1] - rows[0][1]) / US_PER_S) / (rows[-1][0] - rows[0][0])
    return factors


def analyse_recording(path: Path) -> RecordingFigures:
    recording = read_recording(path)
    samples = [s for s in recording.samples if not s["key"].startswith("#")]
    times: dict[str, list[float]] = {}
    for s in samples:
        times.setdefault(s["key"], []).append(s["recv_wall_s"])
    tracker = SequenceTracker()
    for s in samples:
        payload = s["payload"]
        tracker.add(s["key"], payload.get("seq") if isinstance(payload, dict) else None)
    kinds: dict[str, KindFigures] = {}
    other: dict[str, int] = {}
    for key, key_times in times.items():
        match = KEY_FORM.match(key)
        if not match:
            other[key] = len(key_times)
            continue
        figures = kinds.setdefault(f"{match['root']}/{match['leaf']}", KindFigures())
        figures.rates_hz[int(match["instance"])] = _rate_hz(key_times)
        counts = tracker.keys[key]
        figures.samples += counts.samples
        figures.dropped += counts.dropped
        figures.seq_restarts += counts.seq_restarts
    all_times = [t for key_times in times.values() for t in key_times]
    summary = next((s["payload"] for s in recording.samples if s["key"] == "#record/summary"), {})
    return RecordingFigures(kinds=kinds, other_keys=other, total_samples=len(samples),
                            span_s=max(all_times) - min(all_times) if all_times else 0.0,
                            real_time_factor=real_time_factors(recording),
                            malformed=int(summary.get("malformed", 0)), recv_wall_s=sorted(all_times))


# ---- running it -------------------------------------------------------------------------------
def sitl_command(stderr_path: Path, *argv: str) -> subprocess.Popen:
    with open(stderr_path, "w") as stderr:   # a file: a full stderr pipe would stall the child
        return subprocess.Popen([sys.executable, "-m", "sitl", *argv], cwd=REPO, text=True,
                                stdout=subprocess.PIPE, stderr=stderr)


def wait_for_line(proc: subprocess.Popen, pattern: str, timeout_s: float) -> list[str]:
    """stdout lines of proc up to the first matching pattern; RuntimeError if none in time."""
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        for line in proc.stdout:
            lines.put(line)
            if re.search(pattern, line):
                return
        lines.put(None)
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout_s)
    seen = []
    while not lines.empty():
        line = lines.get()
        if line is None:
            break
        seen.append(line.rstrip("\n"))
    if reader.is_alive() or not seen or not re.search(pattern, seen[-1]):
        raise RuntimeError(f"no line matching {pattern!r} within {timeout_s:g} s: {seen}")
    return seen


def stop_process(proc: subprocess.Popen, timeout_s: float) -> str:
    """SIGINT, then SIGKILL after timeout_s; the rest of its stdout."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=timeout_s)[0] or ""
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate(timeout=5)[0] or ""


@dataclass
class Run:
    recording: RecordingFigures
    recorder_exit: int
    recorder_summary: list[str]
    snapshots: list[tuple[float, dict]]   # (unix s of arrival, monitor snapshot)
    monitor_wall_s: float
    cpu: CpuWindow
    unrecorded: dict[str, dict[int, float]] = field(default_factory=dict)  # kind -> instance -> Hz
    step_costs: dict[str, dict[str, float]] = field(default_factory=dict)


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
               monitor_wall_s=t1_s - t0_s, cpu=cpu, unrecorded=unrecorded)


# ---- report -----------------------------------------------------------------------------------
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


def monitor_share(run: Run) -> tuple[int, int]:
    """(samples the monitor ingested, samples the recorder got) between the first and the last
    snapshot of the run, by the monitor's own sample counter and the recording's receive times."""
    (wall0, first), (wall1, last) = run.snapshots[0], run.snapshots[-1]
    return last["samples"] - first["samples"], run.recording.samples_between(wall0, wall1)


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
    lines = []
    for role, figures in costs.items():
        parts = " ".join(f"{k}={v:.0f}" for k, v in figures.items())
        lines.append(f"  {role:<14} us per sensor step (mean of the vehicles' exit logs): {parts}")
    return ["per-step costs logged on exit:"] + lines if lines else []


def verdicts(run: Run, args) -> list[tuple[bool, str]]:
    figures = run.recording
    results = []
    short = []
    for kind, nominal in NOMINAL_HZ.items():
        rates = figures.kinds.get(kind, KindFigures()).rates_hz
        floor = (1 - RATE_TOLERANCE) * nominal * args.speed
        low = min(rates.values(), default=0.0)
        if len(rates) < args.vehicles or low < floor:
            short.append(f"{kind} min {low:.3g} Hz < {floor:.3g} over {len(rates)} vehicles")
    results.append((not short, "every vehicle keeps its telemetry rate (within "
                    f"{RATE_TOLERANCE:.0%} of nominal x speed)" + (": " + "; ".join(short) if short else "")))
    dropped = sum(k.dropped for k in figures.kinds.values())
    results.append((dropped == 0 and run.recorder_exit == 0,
                    f"recorder drops nothing: {dropped} seq gaps in {figures.total_samples} samples, "
                    f"exit {run.recorder_exit}"))
    factors = list(figures.real_time_factor.values())
    low_rtf = min(factors, default=0.0)
    results.append((len(factors) == args.vehicles and low_rtf >= (1 - RATE_TOLERANCE) * args.speed,
                    f"simulators keep --speed {args.speed:g}: slowest {low_rtf:.3f}x over {len(factors)}"))
    results.append(monitor_verdict(run, args))
    return results


def monitor_verdict(run: Run, args) -> tuple[bool, str]:
    """The monitor keeps up when it sees every vehicle, ingests what the recorder got, redraws
    at the asked rate and its freshest sample stays fresh."""
    if len(run.snapshots) < 2:
        return False, "monitor keeps up: fewer than 2 snapshots"
    last = run.snapshots[-1][1]
    refresh_hz = len(run.snapshots) / run.monitor_wall_s
    ages = [a for a in (newest_age_s(s) for _, s in run.snapshots) if a is not None]
    ingested, recorded = monitor_share(run)
    share = ingested / max(recorded, 1)
    ok = (len(last["vehicles"]) == args.vehicles and share >= MONITOR_SHARE and bool(ages)
          and max(ages) <= MAX_NEWEST_AGE_S and refresh_hz >= MONITOR_REFRESH_SHARE / MONITOR_REFRESH_S)
    return ok, (f"monitor keeps up: {len(last['vehicles'])}/{args.vehicles} vehicles, "
                f"{share * 100:.1f} % of the recorder's samples (>= {MONITOR_SHARE:.0%}), refresh "
                f"{refresh_hz:.2f} Hz (>= {MONITOR_REFRESH_SHARE / MONITOR_REFRESH_S:.1f}), newest sample "
                f"at most {max(ages, default=math.inf) * 1e3:.0f} ms old (<= {MAX_NEWEST_AGE_S * 1e3:.0f})")


def report(run: Run, args) -> bool:
    figures = run.recording
    print(f"\nfleet load: {args.vehicles} vehicles, --speed {args.speed:g}, {run.monitor_wall_s:.1f} s")
    for line in rate_table(run, args):
        print(line)
    unrecorded_hz = sum(sum(rates.values()) for rates in run.unrecorded.values())
    recorded_hz = figures.total_samples / max(figures.span_s, 1e-9)
    print(f"total: {figures.total_samples} messages recorded in {figures.span_s:.1f} s = {recorded_hz:.0f} "
          f"messages/s (malformed {figures.malformed})"
          + (f"; with {UNRECORDED_KEYS} {recorded_hz + unrecorded_hz:.0f} messages/s" if args.bridge_load else ""))
    factors = list(figures.real_time_factor.values())
    if factors:
        low, mid, high = spread(factors)
        print(f"real-time factor (truth time_usec / wall): min {low:.3f}  median {mid:.3f}  max {high:.3f}")
    for line in monitor_lines(run) + cpu_lines(run.cpu) + step_cost_lines(run.step_costs):
        print(line)
    print("recorder: " + ("\n  ".join(run.recorder_summary[:1]) or f"exit {run.recorder_exit}"))
    results = verdicts(run, args)
    for ok, text in results:
        print(f"{'PASS' if ok else 'FAIL'}  {text}")
    return all(ok for ok, _ in results)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    workdir = Path(tempfile.mkdtemp(prefix="fleet-load-"))
    config = StackConfig(vehicles=args.vehicles, speed=args.speed, zenoh_listen=free_tcp_endpoint(),
                         ports=StackPorts.offset(args.port_offset), log_dir=workdir / "logs")
    print(f"fleet load: starting {args.vehicles} vehicles at --speed {args.speed:g} "
          f"(router {config.zenoh_endpoint}, port offset {args.port_offset}, files in {workdir})", flush=True)
    try:
        started_s = time.monotonic()
        with Stack(config, progress=lambda text: print(f"  stack: {text}", flush=True)) as stack:
            print(f"  stack ready in {time.monotonic() - started_s:.1f} s; measuring {args.duration:g} s", flush=True)
            run = measure(stack, args, workdir / "fleet.jsonl")
        run.step_costs = step_costs(stack.log_dir, config.instances)   # logged as they stopped
    except (StackError, RuntimeError) as exc:
        print(f"fleet load: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if not args.keep:
            shutil.rmtree(workdir, ignore_errors=True)
    return 0 if report(run, args) else 1


if __name__ == "__main__":
    sys.exit(main())
