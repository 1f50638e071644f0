"""Lockstep throughput: `sitl run --speed 0` against the minimal scripted responder.

    python bench/lockstep.py [--sim-s 20] [--physics-hz 1000] [--tcp] [--throttle 0.6]

Starts the simulator and tests/integration/scripted_autopilot.py as two processes over loopback,
runs N sim seconds of 250 Hz HIL (HIL_SENSOR + HIL_GPS + HIL_STATE_QUATERNION out, one
HIL_ACTUATOR_CONTROLS back per step) and prints the real-time factor, the message rates and the
simulator's per-step cost breakdown (from its summary line). Target: >= 25x real time with
1 kHz physics.
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))   # bench.fleetbench and contract from this checkout

from bench.fleetbench.step_costs import last_step_costs  # noqa: E402
from contract.step_costs import SITL_PROCESS, STEP_COSTS_KIND  # noqa: E402

STEP_COSTS_LINE = f'"kind": "{STEP_COSTS_KIND}"'   # the exit JSON line (contract/step_costs.py)
RESPONDER = REPO / "tests" / "integration" / "scripted_autopilot.py"
TARGET_REAL_TIME_FACTOR = 25.0


def free_port(kind: int) -> int:
    with socket.socket(socket.AF_INET, kind) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_for_line(proc: subprocess.Popen, pattern: str, timeout_s: float) -> list[str]:
    """stderr lines of proc up to the first matching `pattern` (bounded wait)."""
    lines, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line.rstrip())
        if re.search(pattern, line):
            return lines
    raise RuntimeError(f"sitl: no line matching {pattern!r}; got:\n" + "\n".join(lines[-20:]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sim-s", type=float, default=20.0, help="sim seconds to run")
    parser.add_argument("--physics-hz", type=int, default=1000)
    parser.add_argument("--tcp", action="store_true", help="HIL over TCP instead of UDP")
    parser.add_argument("--throttle", type=float, default=0.6, help="armed throttle of the responder")
    args = parser.parse_args()

    port = free_port(socket.SOCK_STREAM if args.tcp else socket.SOCK_DGRAM)
    sim_cmd = [sys.executable, "-m", "sitl", "run", "--speed", "0", "--no-zenoh",
               "--hil-port", str(port), "--physics-hz", str(args.physics_hz)]
    if args.tcp:
        sim_cmd.append("--tcp")
    sim = subprocess.Popen(sim_cmd, cwd=REPO, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
    try:
        wait_for_line(sim, r"sitl ready:", 120.0)
        responder_cmd = [sys.executable, str(RESPONDER), "--port", str(port), "--sim-s",
                         str(args.sim_s), "--throttle", str(args.throttle)]
        if args.tcp:
            responder_cmd.append("--tcp")
        out = subprocess.run(responder_cmd, capture_output=True, text=True, timeout=600)
        if out.returncode != 0:
            raise RuntimeError(f"responder failed:\n{out.stderr}")
        result = json.loads(out.stdout.strip().splitlines()[-1])
        sim.send_signal(signal.SIGTERM)
        exit_lines = wait_for_line(sim, STEP_COSTS_LINE, 30.0)   # logged right after "sitl stopped:"
        sim.wait(10)
    finally:
        if sim.poll() is None:
            sim.kill()
            sim.wait(10)

    sim_s, wall_s = result["sim_s"], result["wall_s"]
    factor = sim_s / wall_s
    sent = sum(result["counts"].values())
    print(f"HIL {'TCP' if args.tcp else 'UDP'} lockstep, physics {args.physics_hz} Hz, "
          f"{sim_s:.1f} sim s in {wall_s:.2f} wall s")
    print(f"real-time factor: {factor:.1f}x (target >= {TARGET_REAL_TIME_FACTOR:.0f}x)")
    print(f"steps per wall second: {result['replies'] / wall_s:.0f}; messages per wall second: "
          f"sim -> autopilot {sent / wall_s:.0f} (totals: {', '.join(f'{k} {v}' for k, v in sorted(result['counts'].items()))}), "
          f"autopilot -> sim {result['replies'] / wall_s:.0f}")
    record = last_step_costs("\n".join(exit_lines), SITL_PROCESS)
    if record is None:
        raise RuntimeError("the simulator logged no step-costs line at exit:\n" + "\n".join(exit_lines[-20:]))
    costs = record["per_step_us"]
    step_us = wall_s / max(result["replies"], 1) * 1e6
    print(f"wall time per step: {step_us:.1f} us; simulator side per step (us): "
          + ", ".join(f"{k} {v:.1f}" for k, v in costs.items()))
    print("  sensors = truth snapshot + sensor models; send = packing + sendto; "
          "wait = waiting for the reply (responder + loopback); physics = wind + substeps")
    return 0 if factor >= TARGET_REAL_TIME_FACTOR else 1


if __name__ == "__main__":
    sys.exit(main())
