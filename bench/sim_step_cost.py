"""The simulator's own CPU cost per lockstep step, without sockets (not a test: printed figures).

    python bench/sim_step_cost.py [--steps 5000] [--repeats 5] [--airframe quad_x]

Runs the real `sitl.lockstep.Simulation` loop (sensors, packing, ground truth, telemetry
encoding, actuator mapping, wind, physics) at --speed 0 against `sitl.hil_memory`'s in-memory
transport, which answers every HIL_SENSOR at once with a HIL_ACTUATOR_CONTROLS frame (hover
throttle, armed, lockstep flag). What remains is the simulator's side of a step; bench/lockstep.py adds the
loopback sockets and the responder. The figure printed is the best of --repeats runs (the
least disturbed by other processes on the machine), with the loop's own per-phase breakdown.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from sitl.actuators import ActuatorMap
from sitl.airframe import load_airframe
from sitl.dynamics import Vehicle
from sitl.environment import GRAVITY_M_S2, Wind
from sitl.geo import DEFAULT_HOME
from sitl.hil_link import HilLink, LinkCounters
from sitl.hil_memory import MemoryTransport, actuator_frame
from sitl.hil_messages import HilPacker
from sitl.lockstep import LoopConfig, Simulation
from sitl.sensors import SensorSuite
from sitl.telemetry import encode_truth

class EncodingTelemetry:
    """Telemetry that encodes the ground-truth payload as ZenohTelemetry does, and drops it."""

    def __init__(self):
        self.published = 0

    truth_heard = True      # a subscriber is there: every truth sample is built and encoded

    def take_reset_request(self) -> bool:
        return False

    def publish_truth(self, seq, t_us, truth, geodetic, armed, wind_ned_m_s) -> None:
        encode_truth(seq, t_us, truth, geodetic, armed, wind_ned_m_s)
        self.published += 1

    def publish_status(self, status: dict) -> None:
        pass


def hover_controls(airframe) -> np.ndarray:
    """Controls that hold the airframe's weight with its rotors at equal speed."""
    w_hover = math.sqrt(airframe.mass_kg * GRAVITY_M_S2 / sum(r.kf_n_s2 for r in airframe.rotors))
    controls = np.zeros(16)
    for channel in airframe.channels:
        if channel.kind == "motor":
            controls[channel.index] = w_hover / airframe.rotors[channel.target].w_max_rad_s
    return controls


def run_once(airframe, steps: int, telemetry: bool) -> Simulation:
    vehicle = Vehicle(airframe)
    packer = HilPacker()
    reply = actuator_frame(hover_controls(airframe), armed=True)
    link = HilLink(MemoryTransport(lambda _t_us: reply, keep_sent=False), LinkCounters(), packer)
    sim = Simulation(LoopConfig(speed=0.0), vehicle, ActuatorMap(airframe),
                     SensorSuite(DEFAULT_HOME, seed=1), Wind((1.0, 0.0, 0.0), 0.5, seed=1),
                     DEFAULT_HOME, link, packer, EncodingTelemetry() if telemetry else None)
    sim.run(lambda: sim.steps >= steps)
    return sim


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="lockstep steps per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs; the best one is printed")
    parser.add_argument("--airframe", default="quad_x")
    parser.add_argument("--no-telemetry", action="store_true", help="no ground-truth encoding")
    args = parser.parse_args()
    airframe = load_airframe(args.airframe)
    run_once(airframe, 50, not args.no_telemetry)     # compile / load the numba kernels
    best = None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        sim = run_once(airframe, args.steps, not args.no_telemetry)
        wall_us = (time.perf_counter() - t0) / sim.steps * 1e6
        if best is None or wall_us < best[0]:
            best = (wall_us, sim)
    wall_us, sim = best
    sim_s_per_step = 4000e-6
    parts = ", ".join(f"{k} {v:.1f}" for k, v in sim.times.per_step_us(sim.steps).items())
    print(f"{args.airframe}, {sim.steps} steps, best of {args.repeats}: {wall_us:.1f} us per step "
          f"of simulator CPU (upper bound on the real-time factor alone: "
          f"{sim_s_per_step / (wall_us * 1e-6):.0f}x)")
    print(f"  per phase (us): {parts}")
    print("  wait = link parsing of the in-memory reply; telemetry = truth payload encoding")
    return 0


if __name__ == "__main__":
    sys.exit(main())
