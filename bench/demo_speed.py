"""Real-time factor of the whole stack flying the demo at --speed 0.

    python bench/demo_speed.py [--airframe quad_x] [--alt 10] [--hover 10] [--repeat 1]

Starts a one-vehicle stack as `sitl demo` does, flies arm -> takeoff -> hover -> land, and prints
the simulated seconds per wall second (target >= 10x on a 2-core machine), the startup time,
and the autopilot's own per-iteration cost from the loop summary it logs on exit. Not a test:
figures only.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from fleet.demo_flight import fly_measured  # noqa: E402
from fleet.stack import Stack, StackConfig, StackPorts  # noqa: E402
from fleet.zenoh_router import free_tcp_endpoint  # noqa: E402
from bench.fleetbench.step_costs import last_step_costs  # noqa: E402
from contract.step_costs import AUTOPILOT_PROCESS  # noqa: E402

TARGET_REAL_TIME_FACTOR = 10.0  # project requirement for the demo at --speed 0 on 2 cores
PORT_OFFSET = 9000  # away from the default ports of a stack the user may be running


def autopilot_loop_cost(log_path: Path) -> str | None:
    """The autopilot's own per-iteration cost line from its log, None if it did not report one."""
    try:
        text = log_path.read_text(errors="replace")
    except OSError:
        return None
    record = last_step_costs(text, AUTOPILOT_PROCESS)   # the JSON line it logs at exit
    if record is None:
        return None
    parts = " ".join(f"{name}={value_us:.1f}" for name, value_us in record["mean_us"].items())
    return (f"{parts} (mean us per iteration over {record['iterations']} iterations; "
            f"max total {record['max_total_us']:.0f} us)")


def run_once(args) -> dict:
    config = StackConfig(airframe=args.airframe, speed=0.0, ports=StackPorts.offset(PORT_OFFSET),
                         zenoh_listen=free_tcp_endpoint())
    t0 = time.monotonic()
    stack = Stack(config, progress=lambda text: print(f"  stack: {text}", flush=True))
    with stack:
        startup_s = time.monotonic() - t0
        result = fly_measured(stack, args.alt, args.hover)
    return {"startup_s": startup_s, "rtf": result.real_time_factor, "vehicle_s": result.flight_vehicle_s,
            "wall_s": result.flight_wall_s, "cost": autopilot_loop_cost(stack.log_dir / "autopilot0.log")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--airframe", default="quad_x")
    parser.add_argument("--alt", type=float, default=10.0)
    parser.add_argument("--hover", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    runs = []
    for k in range(args.repeat):
        print(f"run {k + 1}/{args.repeat}: {args.airframe}, alt {args.alt:g} m, hover {args.hover:g} s, --speed 0", flush=True)
        run = run_once(args)
        runs.append(run)
        print(f"  startup {run['startup_s']:.1f} s; flight {run['vehicle_s']:.1f} s simulated in {run['wall_s']:.1f} s "
              f"wall: real-time factor {run['rtf']:.1f}x", flush=True)
        print(f"  autopilot loop cost: {run['cost'] or 'not reported in its log'}", flush=True)
    best = max(r["rtf"] for r in runs)
    verdict = "meets" if best >= TARGET_REAL_TIME_FACTOR else "is below"
    print(f"real-time factor (best of {len(runs)}): {best:.1f}x, {verdict} the {TARGET_REAL_TIME_FACTOR:g}x target")
    return 0


if __name__ == "__main__":
    sys.exit(main())
