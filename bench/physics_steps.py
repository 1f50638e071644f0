"""Physics steps per second for quad_x at 1 kHz on one core (target >= 50,000).

Prints the rate for single `Vehicle.step` calls and for `step_n(4, ...)` calls (the lockstep
loop's 4 physics steps per 250 Hz sensor step), in hover (no ground contact) and at rest on the
ground (contact solver active). Not a test: a printed figure.

    python bench/physics_steps.py [--seconds 2.0]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from sitl.airframe import load_airframe
from sitl.dynamics import PHYSICS_DT_S, Vehicle
from sitl.environment import GRAVITY_M_S2

TARGET_STEPS_PER_S = 50_000


def hovering(airframe) -> tuple[Vehicle, np.ndarray]:
    w = math.sqrt(airframe.mass_kg * GRAVITY_M_S2 / sum(r.kf_n_s2 for r in airframe.rotors))
    w_cmd = np.full(len(airframe.rotors), w)
    vehicle = Vehicle(airframe)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -10.0), rotor_w_rad_s=w_cmd)
    return vehicle, w_cmd


def resting(airframe) -> tuple[Vehicle, np.ndarray]:
    return Vehicle(airframe), np.full(len(airframe.rotors), 100.0)


def rate(vehicle: Vehicle, w_cmd: np.ndarray, per_call: int, seconds: float) -> float:
    """Physics steps per wall second, calling step (per_call 1) or step_n(per_call)."""
    wind = np.zeros(3)
    servo = np.zeros(vehicle.n_servos)
    calls = 0
    start = time.perf_counter()
    deadline = start + seconds
    while True:
        for _ in range(1000):
            if per_call == 1:
                vehicle.step(PHYSICS_DT_S, w_cmd, servo, wind)
            else:
                vehicle.step_n(per_call, PHYSICS_DT_S, w_cmd, servo, wind)
        calls += 1000
        now = time.perf_counter()
        if now >= deadline:
            return calls * per_call / (now - start)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per figure")
    args = parser.parse_args()
    airframe = load_airframe("quad_x")
    t0 = time.perf_counter()
    Vehicle(airframe).step(PHYSICS_DT_S, np.zeros(4))  # compile or load the numba cache
    print(f"first step (numba compile or cache load): {time.perf_counter() - t0:.2f} s")
    print(f"quad_x, dt {PHYSICS_DT_S * 1e3:.0f} ms, target {TARGET_STEPS_PER_S:,} steps/s")
    worst = math.inf
    for label, make in (("hover", hovering), ("on ground", resting)):
        for per_call, call in ((1, "step"), (4, "step_n(4)")):
            vehicle, w_cmd = make(airframe)
            steps_per_s = rate(vehicle, w_cmd, per_call, args.seconds)
            worst = min(worst, steps_per_s)
            print(f"  {label:9s} {call:10s} {steps_per_s:12,.0f} steps/s "
                  f"({1e6 / steps_per_s:.2f} us/step)")
    verdict = "meets" if worst >= TARGET_STEPS_PER_S else "MISSES"
    print(f"slowest {worst:,.0f} steps/s: {verdict} the {TARGET_STEPS_PER_S:,} target")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
