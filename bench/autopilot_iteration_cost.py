"""The autopilot's own CPU cost per lockstep iteration, without a simulator process (not a test:
printed figures).

    python bench/autopilot_iteration_cost.py [--airframe quad_x] [--repeats 3] [--profile]

One process, one thread: the simulator's physics and sensors (sitl.dynamics, sitl.sensors,
sitl.hil_messages) make the HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION frames of each step and
send them over loopback UDP to a real `AutopilotApp` (no Zenoh); `app.step_once()` receives,
decodes, runs the flight core, commander and MAVLink interface and sends its
HIL_ACTUATOR_CONTROLS, which drives the physics of the next step. The flight is the demo's
(converge, arm, take off to 10 m, hover 10 s, land, disarm). What is timed is step_once alone
(process CPU and wall), so the figure is what the autopilot costs the lockstep loop per step,
without scheduler wake-ups; the best of --repeats runs is printed, with the app's own stage
breakdown. --profile prints the top functions (cProfile, cumulative) of one run.
"""

from __future__ import annotations

import argparse
import socket
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from autopilot.app import AutopilotApp  # noqa: E402
from autopilot.hil.link import HilAddress  # noqa: E402
from autopilot.mavlink.endpoints import default_endpoints  # noqa: E402
from autopilot.wiring import AppConfig  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402
from sitl.actuators import ActuatorMap  # noqa: E402
from sitl.airframe import load_airframe  # noqa: E402
from sitl.dynamics import Vehicle  # noqa: E402
from sitl.geo import DEFAULT_HOME, ned_to_geodetic  # noqa: E402
from sitl.hil_messages import HilPacker  # noqa: E402
from sitl.sensors import SensorSuite  # noqa: E402

SENSOR_PERIOD_US = 4000        # 250 Hz HIL_SENSOR
PHYSICS_SUBSTEPS = 4           # 1 kHz physics
STATE_PERIOD_US = 20_000       # HIL_STATE_QUATERNION at the simulator's default 50 Hz


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class InProcessSim:
    """The simulator's side of a step: truth -> frames out; actuator frame in -> physics."""

    def __init__(self, airframe: str) -> None:
        frame = load_airframe(airframe)
        self.vehicle = Vehicle(frame)
        self.sensors = SensorSuite(DEFAULT_HOME, seed=1)
        self.actuators = ActuatorMap(frame)
        self.packer = HilPacker()
        self.w_cmd, self.servo_cmd = self.actuators.new_outputs()
        self.controls = np.zeros(16)
        self.armed = False
        self.t_us = SENSOR_PERIOD_US
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.peer = None
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True

    def send_step(self) -> None:
        truth = self.vehicle.truth()
        frames = [self.packer.pack_hil_sensor(self.sensors.sample_hil_sensor(self.t_us, truth))]
        gps = self.sensors.sample_gps(self.t_us, truth)
        if gps is not None:
            frames.append(self.packer.pack_hil_gps(gps))
        if self.t_us % STATE_PERIOD_US == 0:
            lat, lon, alt = ned_to_geodetic(DEFAULT_HOME, truth.pos_ned_m)
            frames.append(self.packer.pack_hil_state_quaternion(self.t_us, truth, lat, lon, alt, 0.0, 0.0))
        for data in frames:
            self.sock.sendto(data, self.peer)

    def take_reply_and_step(self) -> bool:
        got = False
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except BlockingIOError:
                break
            self.peer = addr
            for msg in self.parser.parse_buffer(data) or []:
                if msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                    self.controls[:] = msg.controls
                    self.armed = bool(msg.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                    got = True
        if got:
            self.actuators.apply(self.controls, self.armed, self.w_cmd, self.servo_cmd)
            self.vehicle.step_n(PHYSICS_SUBSTEPS, SENSOR_PERIOD_US * 1e-6 / PHYSICS_SUBSTEPS, self.w_cmd,
                                self.servo_cmd)
            self.t_us += SENSOR_PERIOD_US
        return got


class Flight:
    """The demo flight, driven through the commander, one phase per call of next_setpoint."""

    def __init__(self, app: AutopilotApp) -> None:
        self.app = app
        self.phase = "converge"
        self.phase_t_us = 0

    def update(self, t_us: int) -> bool:
        cmd = self.app.commander
        if self.phase == "converge" and cmd.home is not None and cmd.status.checks_ok:
            assert cmd.request_arm().ok and cmd.request_takeoff_above_home(10.0).ok
            self.phase, self.phase_t_us = "takeoff", t_us
        elif self.phase == "takeoff" and cmd.mode_name == "AUTO.LOITER":
            self.phase, self.phase_t_us = "hover", t_us
        elif self.phase == "hover" and t_us - self.phase_t_us >= 10_000_000:
            assert cmd.request_land().ok
            self.phase, self.phase_t_us = "land", t_us
        elif self.phase == "land" and not cmd.armed:
            self.phase = "done"
        return self.phase != "done"


def run_once(airframe: str, profile: bool) -> dict:
    sim = InProcessSim(airframe)
    endpoints = default_endpoints(0, gcs_remote_port=free_udp_port(), gcs_bind_port=free_udp_port(),
                                  api_remote_port=free_udp_port(), api_bind_port=free_udp_port())
    app = AutopilotApp(AppConfig(airframe=airframe, instance=0, hil=HilAddress("udp", "127.0.0.1", sim.port),
                                 endpoints=endpoints, zenoh=False))
    flight = Flight(app)
    # the first HEARTBEAT tells the simulator where the autopilot is
    deadline = time.monotonic() + 5.0
    while sim.peer is None and time.monotonic() < deadline:
        app.step_once()
        sim.take_reply_and_step()
    if sim.peer is None:
        raise SystemExit("no HEARTBEAT from the autopilot")
    profiler = None
    if profile:
        import cProfile
        profiler = cProfile.Profile()
    cpu_s = wall_s = 0.0
    steps = 0
    in_flight_steps = 0
    while flight.update(app.time_us()) and sim.t_us < 200_000_000:
        sim.send_step()
        c0, w0 = time.process_time(), time.perf_counter()
        if profiler is not None:
            profiler.enable()
        app.step_once()
        if profiler is not None:
            profiler.disable()
        cpu_s += time.process_time() - c0
        wall_s += time.perf_counter() - w0
        steps += 1
        in_flight_steps += flight.phase != "converge"
        if not sim.take_reply_and_step():
            raise SystemExit(f"no HIL_ACTUATOR_CONTROLS for the step at t={sim.t_us} us")
    summary = app.stats.summary(app.time_us())
    app.close()
    if profiler is not None:
        import pstats
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(40)
    return {"cpu_us": cpu_s / steps * 1e6, "wall_us": wall_s / steps * 1e6, "steps": steps,
            "flight_steps": in_flight_steps, "phase": flight.phase, "stats": summary}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--airframe", default="quad_x")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    results = []
    for k in range(args.repeats):
        r = run_once(args.airframe, args.profile and k == 0)
        results.append(r)
        print(f"run {k + 1}/{args.repeats}: {r['steps']} iterations ({r['flight_steps']} armed, flight "
              f"{r['phase']}): {r['cpu_us']:.1f} us CPU, {r['wall_us']:.1f} us wall per iteration")
        print(f"  app stages: {r['stats']}")
    best = min(results, key=lambda r: r["cpu_us"])
    print(f"autopilot iteration cost (best of {args.repeats}): {best['cpu_us']:.1f} us CPU, "
          f"{best['wall_us']:.1f} us wall; at most {1e6 / 250 / best['wall_us']:.0f}x real time from the "
          f"autopilot alone")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
