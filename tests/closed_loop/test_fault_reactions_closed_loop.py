"""Each fault, both kinds, flown in closed loop (commander + navigator + flight core on the
simulator's physics and sensors, in process, default noise): the reaction, when it started after
the fault, and where the vehicle ended relative to the fault point (ground truth).

Every flight: take off to 10 m, hold 3 s, then the fault; it runs until the vehicle disarmed, or
FLIGHT_AFTER_FAULT_S of sim time. Simulator faults (the autopilot is not told: sitl/faults) are
marked "sim", injected ones (MAV_CMD_INJECT_FAILURE, SYS_FAILURE_EN 1) "inj". The parameters are
what a PX4 user sets for such a test: COM_ACT_FAIL_ACT 2 (Land) and CA_FAILURE_MODE 1 (remove the
motor) for the motor failures, CBRK_FLIGHTTERM 0 where a termination is allowed.

    python -m pytest -n 0 -s tests/closed_loop/test_fault_reactions_closed_loop.py -k table

prints the table (docs/faults.md "Reactions" has it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest

from autopilot.events import CRITICAL
from autopilot.faults.injection import ACCEL, BARO, GPS, GYRO, MAG, MOTOR, OFF, STUCK, WRONG
from commander_flight import Flight

TAKEOFF_M = 10.0
HOLD_BEFORE_S = 3.0
FLIGHT_AFTER_FAULT_S = 45.0
MOTOR_LAND = (("COM_ACT_FAIL_ACT", 2), ("CA_FAILURE_MODE", 1))   # Land, remove the failed motor
TERMINATION_ALLOWED = (("CBRK_FLIGHTTERM", 0),)
# Descend after a GPS loss: EKF2_NOAID_TOUT (5 s) of dead reckoning, then COM_POS_FS_DELAY (1 s),
# the commander steps at 50 Hz
GPS_LOSS_DELAY_S = (5.9, 6.1)
IMU_LOSS_DELAY_S = (1.0, 1.05)   # no healthy IMU sample for 1 s, then the next 50 Hz commander step
DRIFT_M = 1.0               # the "1 m away after" column: when the vehicle first was this far from the fault point


@dataclass(frozen=True)
class Case:
    name: str                   # the fault as the table names it
    fault: str                  # "sim:<spec>" or "inj:<unit>:<type>:<instance>"
    airframe: str = "quad_x"
    overrides: tuple = ()       # (name, value) parameter pairs
    reaction: str = "none"      # the mode (or TERMINATION) the reaction flies; "none": no failsafe
    delay_s: tuple[float, float] | None = None   # bounds of the delay from the fault to the reaction
    end_m: float = 1.0          # bound of the horizontal distance from the fault point at the end
    max_m: float = math.inf     # bound of the largest distance on the way
    stays_s: float = 0.0        # the vehicle stays within DRIFT_M of the fault point at least this long (sim s)


CASES = (
    # Descend is level by the estimate without horizontal control (PX4): the vehicle keeps the velocity the
    # dead reckoning left it and drifts with the tilt estimate's error: 1.7-7.6 m over seeds 0-5 (8 m takeoff)
    Case("GPS jam (sim)", "sim:gps-jam", reaction="DESCEND", delay_s=GPS_LOSS_DELAY_S, end_m=10.0, max_m=10.0),
    Case("GPS off (inj)", f"inj:{GPS}:{OFF}:0", reaction="DESCEND", delay_s=GPS_LOSS_DELAY_S, end_m=10.0, max_m=10.0),
    # the innovation gate rejects the step while the velocity-aided position is sure of itself; the
    # position's uncertainty grows without position fusion and the gate lets the offset in after ~15 s
    Case("GPS spoof 5 m step (sim)", "sim:gps-spoof:5,0,0", end_m=5.5, max_m=5.5, stays_s=10.0),
    # the estimator's own GPS data checks (estimator/gps_data_checks.py): a stuck fix is stale after 1 s, a
    # wrong velocity (PX4's +5 / -8 m/s) disagrees with the positions; neither is fused, the position is lost
    Case("GPS stuck (inj)", f"inj:{GPS}:{STUCK}:0", reaction="DESCEND", delay_s=(6.5, 7.2), end_m=10.0, max_m=10.0),
    Case("GPS wrong (inj)", f"inj:{GPS}:{WRONG}:0", reaction="DESCEND", delay_s=GPS_LOSS_DELAY_S, end_m=10.0,
         max_m=10.0),
    Case("GPS spoof 20 m over 20 s (sim)", "sim:gps-spoof:20,0,0:ramp=20", end_m=21.0, max_m=21.0),
    *(Case(f"motor {i} stopped, hex_x (sim)", f"sim:motor:{i}", "hex_x", MOTOR_LAND, "AUTO.LAND", (0.0, 0.5), 1.0, 6.0)
      for i in range(6)),
    # a quad without one motor cannot hover (two rotors at full thrust carry 0.92 of the Iris's weight)
    # nor hold yaw: it comes down spinning and drifts while it does; never away (5 m of a 10 m fall)
    Case("motor 0 stopped, quad_x (sim)", "sim:motor:0", "quad_x", MOTOR_LAND, "AUTO.LAND", (0.0, 0.5), 5.0, 5.0),
    Case("motor 1 off, quad_x, COM_ACT_FAIL_ACT 4 (inj)", f"inj:{MOTOR}:{OFF}:1", "quad_x",
         (("COM_ACT_FAIL_ACT", 4),), "TERMINATION", (0.0, 0.05), 2.0, 2.0),
    Case("motor 1 off, quad_x, PX4 defaults (inj)", f"inj:{MOTOR}:{OFF}:1", "quad_x", reaction="warning only",
         end_m=5.0, max_m=5.0),
    Case("prop 0 loses 50 %, hex_x (sim)", "sim:prop:0:0.5", "hex_x", MOTOR_LAND, end_m=1.0, max_m=5.0),
    Case("gust 8 m/s, 1 s rise, 5 s (sim)", "sim:gust:8,0,0:rise=1@+5", end_m=1.0, max_m=3.0),
    Case("baro stuck (inj)", f"inj:{BARO}:{STUCK}:0", end_m=1.0, max_m=1.0),
    Case("mag stuck (inj)", f"inj:{MAG}:{STUCK}:0", end_m=1.0, max_m=1.0),
    Case("mag off (inj)", f"inj:{MAG}:{OFF}:0", end_m=1.0, max_m=1.0),
    Case("baro off (inj)", f"inj:{BARO}:{OFF}:0", end_m=1.0, max_m=1.0),
    Case("accel off (inj)", f"inj:{ACCEL}:{OFF}:0", reaction="TERMINATION", delay_s=IMU_LOSS_DELAY_S,
         end_m=3.0, max_m=3.0),
    # a stuck gyro on the one IMU cannot be told from a still vehicle (PX4 neither): control is lost, the
    # vehicle tumbles to the ground in ~3 s; upside down there, motors running, its accelerometer reads out
    # of range for more than a second and it terminates
    Case("gyro stuck (inj)", f"inj:{GYRO}:{STUCK}:0", reaction="TERMINATION", delay_s=(0.0, 20.0), end_m=10.0,
         max_m=10.0),
    Case("gyro off (inj)", f"inj:{GYRO}:{OFF}:0", reaction="TERMINATION", delay_s=IMU_LOSS_DELAY_S,
         end_m=3.0, max_m=3.0),
)


@dataclass(frozen=True)
class Outcome:
    case: Case
    reaction: str               # the first mode after the fault (TERMINATION, DESCEND ...), "warning only", "none"
    first_text: str             # the first failsafe event after the fault
    delay_s: float              # sim s from the fault to that mode change; NaN: none
    end_m: float                # horizontal distance from the fault point at the end (truth)
    max_m: float                # the largest one on the way
    drift_s: float              # sim s from the fault until the vehicle was DRIFT_M from the fault point; NaN: never
    disarmed: bool
    flown_s: float              # sim s from the fault to the end

    def row(self) -> str:
        delay = "-" if math.isnan(self.delay_s) else f"{self.delay_s:.2f}"
        drift = "-" if math.isnan(self.drift_s) else f"{self.drift_s:.1f}"
        end = "disarmed on the ground" if self.disarmed else f"armed {self.flown_s:.0f} s after"
        return (f"| {self.case.name} | {self.reaction} | {delay} | {self.end_m:.2f} | {self.max_m:.2f} | {drift} "
                f"| {end} |")


TABLE_HEADER = ("| fault | reaction | delay (sim s) | end distance (m) | largest distance (m) | 1 m away after (s) "
                "| end |\n|---|---|---|---|---|---|---|")


def _start_fault(f: Flight, fault: str) -> None:
    kind, _, rest = fault.partition(":")
    if kind == "sim":
        f.loop.sim_fault(rest)
        return
    unit, failure, instance = (int(x) for x in rest.split(":"))
    result = f.loop.injection.request(True, unit, failure, instance)
    assert result.result == 0, result


@lru_cache(maxsize=None)
def flown(case: Case) -> Outcome:
    f = Flight({"SYS_FAILURE_EN": 1, **dict(case.overrides)}, airframe_name=case.airframe)
    f.take_off(TAKEOFF_M)
    f.run(HOLD_BEFORE_S)
    point = f.loop.truth().pos_ned_m.copy()
    t0, n_events, mode_before = f.t_s, len(f.events_seen), f.cmd.mode_name
    _start_fault(f, case.fault)
    largest, reaction, reaction_t, drift_t = 0.0, None, math.nan, math.nan
    position = f.loop.vehicle.truth_view().pos_ned_m     # a view the step refreshes below
    while f.cmd.armed and f.t_s - t0 < FLIGHT_AFTER_FAULT_S:
        f.step()
        f.loop.vehicle.truth_view()
        distance = math.hypot(position[0] - point[0], position[1] - point[1])
        largest = max(largest, distance)
        if distance >= DRIFT_M and math.isnan(drift_t):
            drift_t = f.t_s - t0
        if reaction is None and f.cmd.mode_name != mode_before:
            reaction, reaction_t = f.cmd.mode_name, f.t_s - t0
    alarms = [e.text for t, e in f.events_seen[n_events:] if e.kind == "failsafe" and e.severity <= CRITICAL]
    if reaction is None:
        reaction = "warning only" if alarms else "none"
    end = float(np.hypot(*(f.loop.truth().pos_ned_m - point)[:2]))
    return Outcome(case, reaction, alarms[0] if alarms else "", reaction_t, end, max(largest, end), drift_t,
                   not f.cmd.armed, f.t_s - t0)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_fault_reaction_delay_and_end_point(case):
    out = flown(case)
    print(f"\n{out.row()}  [{out.first_text}]")
    assert out.reaction == case.reaction, f"{out.row()}: reaction {out.reaction!r}, want {case.reaction!r}"
    if case.delay_s is not None:
        lo, hi = case.delay_s
        assert lo <= out.delay_s <= hi, f"{out.row()}: delay {out.delay_s:.2f} s outside [{lo}, {hi}]"
    assert out.end_m <= case.end_m, f"{out.row()}: ended {out.end_m:.2f} m from the fault point, bound {case.end_m}"
    assert not out.drift_s < case.stays_s, f"{out.row()}: {DRIFT_M} m away after {out.drift_s:.1f} s, want >= {case.stays_s}"
    assert out.max_m <= case.max_m, f"{out.row()}: went {out.max_m:.2f} m from the fault point, bound {case.max_m}"
    if case.reaction in ("DESCEND", "AUTO.LAND", "TERMINATION") and case.fault != f"inj:{GYRO}:{STUCK}:0":
        # PX4 disarms once landed; the vehicle lying upside down after a crash is never "landed"
        assert out.disarmed, f"{out.row()}: still armed {out.flown_s:.0f} s after the fault"


def test_table():
    """The table of docs/faults.md; and every reaction that changed the mode was announced by a
    failsafe event (CRITICAL or worse, hence a STATUSTEXT) after the fault."""
    outcomes = [flown(c) for c in CASES]
    print("\n" + TABLE_HEADER + "\n" + "\n".join(o.row() for o in outcomes))
    silent = [o.row() for o in outcomes if o.reaction not in ("none", "warning only") and not o.first_text]
    assert not silent, f"mode changed without a failsafe event: {silent}"


def test_no_false_motor_or_attitude_alarm_in_normal_flight():
    """Takeoff, a 20 m reposition at cruise speed in a 6 m/s wind with 1 m/s turbulence, a hold, a
    landing: neither the motor detector nor the attitude check fires; the largest missing thrust
    fraction the detector saw stays well under FD_MOT_RES_THR."""
    f = Flight({}, airframe_name="quad_x")
    f.loop.set_wind((0.0, 6.0, 0.0), 1.0, ramp_s=5.0)
    n_events = len(f.events_seen)
    f.take_off(TAKEOFF_M)
    worst = 0.0
    target = f.loop.core.estimate.pos_ned_m + np.array([20.0, 0.0, 0.0])
    lat, lon, _ = f.loop.core.estimate.origin.to_geodetic(target)
    assert f.cmd.request_reposition(lat, lon).ok
    for what in ("reposition", "land"):
        t0 = f.t_s
        while (f.cmd.status.nav_phase != "hold" if what == "reposition" else f.cmd.armed):
            assert f.t_s - t0 < 60.0, f"{what} not done in 60 s: {f.log[-5:]}"
            f.step()
            worst = max(worst, float(f.cmd.motor_failure_detector.missing_fraction.max()))
        if what == "reposition":
            f.run(3.0)
            assert f.cmd.request_land().ok
    alarms = [e.text for _, e in f.events_seen[n_events:] if e.kind == "failsafe"]
    print(f"\nlargest missing thrust fraction in flight {worst:.3f} (FD_MOT_RES_THR 0.2); alarms {alarms}")
    assert alarms == [], alarms
    assert worst < 0.5 * 0.2, f"missing fraction {worst:.3f} comes near the threshold"


def test_stuck_baro_and_mag_are_reported_unhealthy():
    """A stuck barometer or magnetometer in a hover reads right but never changes: stale after PX4's
    DataValidator count (estimator/stale_data.py), not fused, its check (SYS_STATUS health) off
    after the 1 s sensor timeout."""
    for unit, check in ((BARO, "baro"), (MAG, "mag")):
        f = Flight({"SYS_FAILURE_EN": 1})
        f.take_off(TAKEOFF_M)
        f.run(HOLD_BEFORE_S)
        t0 = f.t_s
        assert f.loop.injection.request(True, unit, STUCK, 0).result == 0
        f.until(lambda: not next(c.ok for c in f.cmd.status.checks if c.name == check), 3.0, f"{check} unhealthy")
        print(f"\n{check} stuck: check off {f.t_s - t0:.2f} s after the failure")
        assert f.t_s - t0 <= 1.0 + 0.41 + 0.12, f"{check} check off {f.t_s - t0:.2f} s after the failure"
