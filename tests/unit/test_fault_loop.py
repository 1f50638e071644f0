"""Faults in the lockstep loop, in memory (sitl.hil_memory): what the HIL messages and the ground
truth show, judged against the same run without the fault (same seed, same replies)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from sitl.actuators import ActuatorMap
from sitl.airframe import load_airframe
from sitl.dynamics import Vehicle
from sitl.environment import Wind
from sitl.faults.inbox import FaultInbox
from sitl.faults.injector import FaultInjector
from sitl.faults.spec import parse_fault_spec
from sitl.geo import DEFAULT_HOME, geodetic_to_ned
from sitl.hil_link import HilLink, LinkCounters
from sitl.hil_memory import MemoryTransport, actuator_frame
from sitl.hil_messages import HilPacker
from sitl.lockstep import START_TIME_US, LoopConfig, Simulation
from sitl.sensors import SensorSuite

S = 1_000_000           # us per s
HOVER_THROTTLE = 0.75   # quad_x hovers at 0.73 of w_max: climbs gently
SEED = 5


class RecordingTelemetry:
    """Keeps the truth payloads and the status dicts, as ZenohTelemetry would put them."""

    truth_heard = True

    def __init__(self):
        self.truth: list[dict] = []
        self.status: list[dict] = []

    def take_reset_request(self) -> bool:
        return False

    def publish_truth(self, seq, t_us, truth, geodetic, armed, wind_ned_m_s) -> None:
        from sitl.telemetry import encode_truth
        self.truth.append(json.loads(encode_truth(seq, t_us, truth, geodetic, armed, wind_ned_m_s)))

    def publish_status(self, status: dict) -> None:
        self.status.append(json.loads(json.dumps(status)))


def hover_reply(t_us: int) -> bytes:
    """Disarmed for 0.2 s, then armed at HOVER_THROTTLE on the four motors."""
    if t_us < 200_000:
        return actuator_frame([0.0] * 16, armed=False, time_usec=t_us)
    return actuator_frame([HOVER_THROTTLE] * 4 + [0.0] * 12, armed=True, time_usec=t_us)


class Run:
    """One in-memory `sitl run` of `steps` sensor steps with the fault specs given."""

    def __init__(self, specs=(), steps: int = 900, reply=hover_reply, inbox_payloads=(),
                 wind=(1.0, 0.0, 0.0)):
        airframe = load_airframe("quad_x")
        self.vehicle = Vehicle(airframe)
        sensors = SensorSuite(DEFAULT_HOME, seed=SEED)
        self.inbox = FaultInbox(len(airframe.rotors))
        self.replies = [self.inbox.submit(p) for p in inbox_payloads]
        self.faults = FaultInjector(self.vehicle, sensors.gps.interference, self.inbox)
        for text in specs:
            self.faults.add(parse_fault_spec(text, len(airframe.rotors)), now_us=START_TIME_US)
        self.transport = MemoryTransport(reply)
        packer = HilPacker()
        self.telemetry = RecordingTelemetry()
        self.sim = Simulation(LoopConfig(speed=0.0), self.vehicle, ActuatorMap(airframe), sensors,
                              Wind(wind, 0.3, seed=SEED), DEFAULT_HOME,
                              HilLink(self.transport, LinkCounters(), packer), packer,
                              self.telemetry, faults=self.faults)
        self.sim.run(lambda: self.sim.steps >= steps)
        parser = mavlink.MAVLink(None)
        self.messages = [parser.decode(bytearray(f)) for f in self.transport.sent]

    def of(self, kind: str) -> list:
        return [m for m in self.messages if m.get_type() == kind]

    def payloads(self, kind: str) -> list[bytes]:
        return [bytes(m.get_payload()) for m in self.of(kind)]


@pytest.fixture(scope="module")
def clean():
    return Run()


def gps_ned_m(msg) -> np.ndarray:
    return geodetic_to_ned(DEFAULT_HOME, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1e3)


def test_gps_jam_gives_no_fix_for_its_duration_and_the_same_fixes_after(clean):
    jammed = Run(["gps-jam@t=1+1"])
    gps = jammed.of("HIL_GPS")
    inside = [m for m in gps if S <= m.time_usec < 2 * S]
    outside = [m for m in gps if not S <= m.time_usec < 2 * S]
    print(f"{len(inside)} HIL_GPS in the jam: fix types {sorted({m.fix_type for m in inside})}, "
          f"satellites {sorted({m.satellites_visible for m in inside})}, eph {inside[0].eph} cm; "
          f"{len(outside)} outside: fix types {sorted({m.fix_type for m in outside})}")
    assert len(inside) == 10, f"{len(inside)} HIL_GPS in the 1 s jam at 10 Hz"
    assert all(m.fix_type == 1 and m.satellites_visible == 0 and m.eph == m.epv == 10_000
               and m.vel == 65535 and m.cog == 65535 for m in inside), inside[0]
    held = gps[gps.index(inside[0]) - 1]
    assert all((m.lat, m.lon, m.alt) == (held.lat, held.lon, held.alt) for m in inside), \
        "a jammed receiver holds its last position"
    assert all(m.fix_type == 3 and m.satellites_visible == 10 for m in outside)
    clean_after = [p for m, p in zip(clean.of("HIL_GPS"), clean.payloads("HIL_GPS")) if m.time_usec >= 2 * S]
    jammed_after = [p for m, p in zip(gps, jammed.payloads("HIL_GPS")) if m.time_usec >= 2 * S]
    assert jammed_after == clean_after and clean_after, "the fixes after the jam differ from a clean run's"
    assert jammed.payloads("HIL_STATE_QUATERNION") == clean.payloads("HIL_STATE_QUATERNION"), \
        "the jam moved the vehicle (truth must not change)"


def test_gps_spoof_moves_the_reported_position_by_its_offset_and_not_the_truth(clean):
    offset = np.array([5.0, -3.0, 2.0])
    spoofed = Run(["gps-spoof:5,-3,2:vel=1,0,-0.5@t=1"])
    pairs = [(a, b) for a, b in zip(clean.of("HIL_GPS"), spoofed.of("HIL_GPS"))]
    before = [(a, b) for a, b in pairs if a.time_usec < S]
    during = [(a, b) for a, b in pairs if a.time_usec >= S]
    shifts = np.array([gps_ned_m(b) - gps_ned_m(a) for a, b in during])
    vel_shift = np.array([[b.vn - a.vn, b.ve - a.ve, b.vd - a.vd] for a, b in during]) / 100.0
    worst_m = float(np.max(np.abs(shifts - offset)))
    print(f"{len(during)} spoofed fixes: position shift {shifts.mean(axis=0).round(4).tolist()} m "
          f"(worst error {worst_m:.4f} m), velocity shift {vel_shift.mean(axis=0).round(3).tolist()} m/s")
    assert all(a.get_payload() == b.get_payload() for a, b in before), "fixes before the spoof changed"
    assert len(during) >= 20 and worst_m < 0.02, f"shift off the {offset} m offset by {worst_m} m " \
                                                  f"(degE7 and mm rounding are ~1 cm)"
    assert np.max(np.abs(vel_shift - [1.0, 0.0, -0.5])) <= 0.011, vel_shift
    assert spoofed.payloads("HIL_STATE_QUATERNION") == clean.payloads("HIL_STATE_QUATERNION")
    # against the truth itself (at the fix's measurement time, 120 ms before it, interpolated
    # between the 50 Hz truth samples): the offset plus the receiver's centimetre noise
    times = np.array([t["time_usec"] for t in spoofed.telemetry.truth], dtype=float)
    pos = np.array([t["pos_ned_m"] for t in spoofed.telemetry.truth])
    errors = []
    for _, b in during:
        measured_us = b.time_usec - 120_000
        truth_ned = np.array([np.interp(measured_us, times, pos[:, k]) for k in range(3)])
        errors.append(float(np.linalg.norm(gps_ned_m(b) - truth_ned - offset)))
    print(f"spoofed fix - (truth + offset): worst {max(errors):.3f} m")
    assert max(errors) < 0.2, f"spoofed fix vs truth + offset: {max(errors):.3f} m"


def test_a_gust_shows_in_the_wind_the_airspeed_and_the_drag(clean):
    gusty = Run(["gust:6,0,0:rise=0.5@t=1+2"])
    # a truth sample at t shows the wind of the step before it (held over [t - 4 ms, t])
    wind = {t["time_usec"] - 4000: t["wind_ned_m_s"][0] - c["wind_ned_m_s"][0]
            for t, c in zip(gusty.telemetry.truth, clean.telemetry.truth)}
    print("gust in the truth's wind (north, m/s):",
          {round(t / S, 2): round(w, 3) for t, w in wind.items() if t % 100_000 == 0})
    assert all(w == 0.0 for t, w in wind.items() if t < S or t >= 3 * S), "gust outside 1 .. 3 s"
    assert wind[1_200_000] == pytest.approx(3.0 * (1 - math.cos(math.pi * 0.2 / 0.5)), abs=1e-12)
    assert all(w == pytest.approx(6.0, abs=1e-12) for t, w in wind.items() if 1_500_000 <= t <= 2_500_000)
    assert wind[2_800_000] == pytest.approx(3.0 * (1 - math.cos(math.pi * 0.2 / 0.5)), abs=1e-12)
    tas = {m.time_usec: m.true_airspeed / 100.0 for m in gusty.of("HIL_STATE_QUATERNION")}
    tas_clean = {m.time_usec: m.true_airspeed / 100.0 for m in clean.of("HIL_STATE_QUATERNION")}
    force = {m.time_usec: m.xacc for m in gusty.of("HIL_STATE_QUATERNION")}     # milli-g, FRD
    force_clean = {m.time_usec: m.xacc for m in clean.of("HIL_STATE_QUATERNION")}
    t_full = 1_524_000
    drag_m_s2 = (force[t_full] - force_clean[t_full]) * 9.80665e-3
    print(f"at {t_full / S} s: airspeed {tas[t_full]:.2f} m/s (clean {tas_clean[t_full]:.2f}); extra "
          f"specific force along x {drag_m_s2:.2f} m/s^2")
    assert tas[t_full] - tas_clean[t_full] > 4.0, (tas[t_full], tas_clean[t_full])
    # rotor in-plane drag 4 x 0.000175 x ~800 rad/s x ~5 m/s / 1.535 kg is ~1.8 m/s^2, body drag less
    assert 1.0 < drag_m_s2 < 5.0, f"gust drag {drag_m_s2:.2f} m/s^2"
    assert all(force[t] == force_clean[t] for t in force if t <= S), "the gust acted before its start"


def test_a_stopped_motor_spins_down_in_the_truth(clean):
    stopped = Run(["motor:2@t=1"])
    rotor = {t["time_usec"]: t["rotor_rad_s"] for t in stopped.telemetry.truth}
    print("rotor 2 (rad/s):", {round(t / S, 3): round(r[2], 1) for t, r in rotor.items()
                              if 960_000 <= t <= 1_300_000})
    assert rotor[984_000][2] > 700.0 and rotor[1_204_000][2] < 1.0, (rotor[984_000], rotor[1_204_000])
    assert all(r[0] > 700.0 for t, r in rotor.items() if 1_000_000 <= t <= 1_204_000)
    sink_m = [t["pos_ned_m"][2] - c["pos_ned_m"][2]
              for t, c in zip(stopped.telemetry.truth, clean.telemetry.truth)]
    assert min(sink_m) >= 0.0 and sink_m[-1] > 0.5, f"down vs the clean run: {sink_m[-1]:.2f} m at the end"


def test_same_seed_and_schedule_are_bit_identical():
    schedule = ["prop:0:0.3@t=0.5", "gust:4,2,0:rise=0.3@t=0.6+1", "gps-spoof:3,0,0:ramp=1@t=0.7",
                "gps-jam@t=1.5+0.5", "motor:3@t=2.2"]
    runs = [Run(schedule) for _ in range(2)]
    for kind in ("HIL_SENSOR", "HIL_GPS", "HIL_STATE_QUATERNION"):
        a, b = runs[0].payloads(kind), runs[1].payloads(kind)
        assert len(a) == len(b) > 0 and a == b, f"{kind}: {sum(x != y for x, y in zip(a, b))} differ"
    assert runs[0].telemetry.truth == runs[1].telemetry.truth
    # the comparison can fail: the faults change the flight from their first start on
    other = Run(schedule[1:])
    sensors = zip(runs[0].of("HIL_SENSOR"), other.of("HIL_SENSOR"))
    differ = [a.time_usec for a, b in sensors if a.get_payload() != b.get_payload()]
    assert differ and differ[0] > 500_000, f"first difference at {differ[:1]} us"


def test_the_status_lists_the_faults_and_the_requests():
    run = Run(["motor:1@t=0.5+1", "gust:2,0,0@t=2.5"], steps=500,
              inbox_payloads=[b"gps-jam@t=1.2", b"motor:7", b"\xff\xfe", b""])
    assert [r["ok"] for r in run.replies] == [True, False, False, False], run.replies
    by_second = {s["time_usec"] // S: s for s in run.telemetry.status}
    first = by_second[0]
    assert first["fault_requests"] == {"accepted": 1, "rejected": 3}, first["fault_requests"]
    assert [(f["spec"], f["state"]) for f in first["faults"]] == [
        ("motor:1@t=0.5+1", "scheduled"), ("gust:2,0,0@t=2.5", "scheduled"),
        ("gps-jam@t=1.2", "scheduled")], first["faults"]
    assert [(f["spec"], f["state"], f["start_usec"], f["end_usec"]) for f in by_second[1]["faults"]] == [
        ("motor:1@t=0.5+1", "active", 500_000, 1_500_000), ("gust:2,0,0@t=2.5", "scheduled", 2_500_000, None),
        ("gps-jam@t=1.2", "scheduled", 1_200_000, None)], by_second[1]["faults"]
    gps = run.of("HIL_GPS")
    assert {m.fix_type for m in gps if m.time_usec >= 1_200_000} == {1}, "the inbox's jam did not act"
