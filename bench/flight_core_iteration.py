"""What one FlightCore iteration (on_sensor + control) costs, beside a floor measured in the
same run (not a test: printed figures).

    python bench/flight_core_iteration.py [--iterations 5000] [--repeats 5] [--airframe quad_x]

The core is fed the samples of a vehicle at rest (HIL_SENSOR every 4 ms with accel, gyro, mag
and baro, HIL_GPS every 100 ms), converged, armed and holding 2 m (3000 iterations first:
numba compiled, estimator converged), then --iterations more are timed. The floor is the same
feed loop with a core whose methods do nothing: what the loop and its arguments cost on this
machine now, so the ratio stays comparable when other work slows the machine down. Best of
--repeats for both. Exit 1 when the core costs more than BOUND_US per iteration (the bound the
unit suite asserted before this measurement moved here).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from autopilot.airframe import load_autopilot_airframe  # noqa: E402
from autopilot.flight_core import FlightCore  # noqa: E402
from autopilot.setpoint import Setpoint  # noqa: E402
from floor_verdict import print_verdict  # noqa: E402  (bench/, the script's folder)

G = 9.80665
MAG_GAUSS = (0.2152, 0.0133, 0.4329)
ALL_FIELDS = 0x1BFF             # HIL_SENSOR fields the simulator refreshes (accel, gyro, mag, baro)
SENSOR_PERIOD_US = 4000
WARM_UP_ITERATIONS = 3000       # compiled, converged, flying
TARGET_US = 60.0                # the design target per iteration (docs/commander.md)
BOUND_US = 150.0


class IdleCore:
    """FlightCore's feeding interface, doing nothing: the floor."""

    def on_sensor(self, *args) -> None:
        pass

    def on_gps(self, *args) -> None:
        pass

    def control(self, *args) -> None:
        pass


def feed(core, t_us: int, steps: int, setpoint: Setpoint, out: np.ndarray) -> int:
    for _ in range(steps):
        t_us += SENSOR_PERIOD_US
        core.on_sensor(t_us, (0.0, 0.0, -G), (0.0, 0.0, 0.0), MAG_GAUSS, 955.0, 15.0, ALL_FIELDS)
        if t_us % 100_000 == 0:
            core.on_gps(t_us, 47.397742, 8.545594, 488.0, (0.0, 0.0, 0.0), 0.9, 1.78, 3, 10)
        core.control(t_us, setpoint, True, out)
    return t_us


def us_per_iteration(core, t_us: int, iterations: int, setpoint: Setpoint, out: np.ndarray) -> float:
    start = time.perf_counter()
    feed(core, t_us, iterations, setpoint, out)
    return (time.perf_counter() - start) / iterations * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=5000, help="timed iterations per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs; the best one is printed")
    parser.add_argument("--airframe", default="quad_x")
    args = parser.parse_args()
    setpoint, out = Setpoint.hold([0.0, 0.0, -2.0]), np.zeros(16)
    core_us, floor_us = [], []
    for _ in range(args.repeats):
        core = FlightCore(load_autopilot_airframe(args.airframe), {})
        t_us = feed(core, 0, WARM_UP_ITERATIONS, setpoint, out)
        core_us.append(us_per_iteration(core, t_us, args.iterations, setpoint, out))
        floor_us.append(us_per_iteration(IdleCore(), t_us, args.iterations, setpoint, out))
    best, floor = min(core_us), min(floor_us)
    print(f"FlightCore on_sensor + control ({args.airframe}): {best:.1f} us per iteration, best of {args.repeats} "
          f"x {args.iterations} (all: {', '.join(f'{u:.1f}' for u in core_us)})")
    print(f"floor, the same loop with a core that does nothing: {floor:.2f} us per iteration")
    return print_verdict(best, floor, BOUND_US, "iteration", digits=1, target_us=TARGET_US)


if __name__ == "__main__":
    sys.exit(main())
