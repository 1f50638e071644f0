"""The lockstep loop in memory (sitl.hil_memory): the cheap truth views change nothing it sends
or publishes, and what it publishes describes the step it is stamped with."""

from __future__ import annotations

import json
import math

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from sitl.actuators import ActuatorMap
from sitl.airframe import load_airframe
from sitl.dynamics import Vehicle
from sitl.environment import Wind
from sitl.geo import DEFAULT_HOME
from sitl.hil_link import HilLink, LinkCounters
from sitl.hil_memory import MemoryTransport, actuator_frame
from sitl.hil_messages import HilPacker
from sitl.lockstep import LoopConfig, Simulation
from sitl.sensors import SensorSuite
from sitl.telemetry import encode_truth

STEPS = 500  # 2 s of sim time


class RecordingTelemetry:
    """Keeps the encoded `sitl/{i}/truth` payloads, as ZenohTelemetry would put them."""

    def __init__(self):
        self.payloads: list[bytes] = []

    truth_heard = True      # a subscriber is there: every truth sample is built and encoded

    def take_reset_request(self) -> bool:
        return False

    def publish_truth(self, seq, t_us, truth, geodetic, armed, wind_ned_m_s) -> None:
        self.payloads.append(encode_truth(seq, t_us, truth, geodetic, armed, wind_ned_m_s))

    def publish_status(self, status: dict) -> None:
        pass


def lift_off_reply(t_us: int) -> bytes:
    """Armed; 0.85 throttle (hover is 0.73) after 0.2 s with a roll wobble, so position,
    attitude and rates move."""
    if t_us < 200_000:
        return actuator_frame([0.0] * 16, armed=True, time_usec=t_us)
    wobble = 0.03 * math.sin(t_us * 1e-6 * 2.0 * math.pi * 3.0)
    return actuator_frame([0.85 + wobble, 0.85 - wobble, 0.85 + wobble, 0.85 - wobble] + [0.0] * 12,
                          armed=True, time_usec=t_us)


def run(copying_truth: bool):
    airframe = load_airframe("quad_x")
    vehicle = Vehicle(airframe)
    if copying_truth:
        vehicle.truth_view = vehicle.truth   # every consumer gets its own arrays
    transport = MemoryTransport(lift_off_reply)
    packer = HilPacker()
    telemetry = RecordingTelemetry()
    sim = Simulation(LoopConfig(speed=0.0), vehicle, ActuatorMap(airframe),
                     SensorSuite(DEFAULT_HOME, seed=3), Wind((2.0, -1.0, 0.0), 0.8, seed=3),
                     DEFAULT_HOME, HilLink(transport, LinkCounters(), packer), packer, telemetry)
    sim.run(lambda: sim.steps >= STEPS)
    return sim, transport.sent, telemetry.payloads


def decode(frames: list[bytes]) -> list:
    parser = mavlink.MAVLink(None)
    return [parser.decode(bytearray(f)) for f in frames]


def test_views_give_the_same_messages_and_payloads_as_copies():
    sim, sent, payloads = run(copying_truth=False)
    _, sent_copy, payloads_copy = run(copying_truth=True)
    assert sim.steps == STEPS and sim.phase.name == "LOCKSTEP", (sim.steps, sim.phase)
    assert len(sent) == len(sent_copy) and len(payloads) == len(payloads_copy) == STEPS // 5, \
        (len(sent), len(sent_copy), len(payloads), len(payloads_copy))
    differ = [i for i, (a, b) in enumerate(zip(sent, sent_copy)) if a != b]
    assert not differ, f"{len(differ)} of {len(sent)} HIL frames differ, first {decode([sent[differ[0]]])}"
    differ = [i for i, (a, b) in enumerate(zip(payloads, payloads_copy)) if a != b]
    assert not differ, f"{len(differ)} truth payloads differ, first at seq {differ[0]}"
    messages = decode(sent)
    fixes = [m for m in messages if m.get_type() == "HIL_GPS"]
    climb_m = max(m.alt for m in messages if m.get_type() == "HIL_STATE_QUATERNION") / 1000.0 \
        - DEFAULT_HOME.alt_m
    assert len(fixes) == 20 and climb_m > 1.0, f"{len(fixes)} GPS fixes, climb {climb_m:.2f} m: not a flight"


def test_published_truth_is_the_state_of_its_time_stamp():
    """Each 50 Hz payload matches the HIL_STATE_QUATERNION of the same step (both from the state
    before that step's physics), not the state after it."""
    _, sent, payloads = run(copying_truth=False)
    states = {m.time_usec: m for m in decode(sent) if m.get_type() == "HIL_STATE_QUATERNION"}
    worst_alt_m, worst_vz_m_s, compared = 0.0, 0.0, 0
    for raw in payloads:
        truth = json.loads(raw)
        state = states[truth["time_usec"]]
        worst_alt_m = max(worst_alt_m, abs(state.alt / 1000.0 - truth["alt_m"]))
        worst_vz_m_s = max(worst_vz_m_s, abs(state.vz / 100.0 - truth["vel_ned_m_s"][2]))
        compared += 1
    climbing = [json.loads(p)["vel_ned_m_s"][2] for p in payloads]
    assert compared == len(payloads) == STEPS // 5
    assert min(climbing) < -1.0, f"fastest climb {-min(climbing):.2f} m/s: the check needs motion"
    # one 4 ms step at > 1 m/s moves > 4 mm: a payload one step off would exceed the mm rounding
    assert worst_alt_m <= 0.0005 + 1e-9 and worst_vz_m_s <= 0.005 + 1e-9, \
        f"payload vs HIL_STATE_QUATERNION: altitude {worst_alt_m * 1000:.2f} mm, vz {worst_vz_m_s:.4f} m/s"
    assert np.isfinite(climbing).all()
