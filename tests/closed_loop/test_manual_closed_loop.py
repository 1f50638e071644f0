"""The manual modes flown closed loop (commander + navigator + real flight core on the simulator's
physics and sensors, default noise, quad_x, in process): a joystick sends MANUAL_CONTROL at 25 Hz of
simulation time, each read as PX4's receiver reads it (autopilot/mavlink/manual_control_receiver.py)
and handed to the commander. The commander's wall clock follows the simulation (the RC-loss timeout
counts on both clocks; here they are one). Judged by ground truth.

One flight: arm in POSCTL with the throttle low, take off on the throttle, centred sticks hold the
position 30 s (issue 10: within 0.3 m RMS), full pitch stick (MPC_VEL_MANUAL), centre and stop;
ALTCTL with centred throttle holds the altitude; STABILIZED tilts with the pitch stick (half and
full: MPC_MAN_TILT_MAX); ACRO's roll rate follows the stick, and full roll stick reaches MC_ACRO_R_MAX (720 deg/s, beyond
MC_ROLLRATE_MAX, as PX4) as fast as the airframe's rotors allow; back in POSCTL the stream stops: Return
(NAV_RCL_ACT 2) within COM_RC_LOSS_T + one commander period. A second flight: AUTO.LOITER after a
takeoff, the sticks moved: POSCTL (COM_RC_OVERRIDE).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from autopilot.airframe import load_autopilot_airframe
from autopilot.commander.manual_params import ManualConfig
from autopilot.control.allocation import Allocator
from autopilot.commander.px4_modes import MAIN_ACRO, MAIN_ALTCTL, MAIN_POSCTL, MAIN_STABILIZED
from autopilot.commander.state_machine import MANUAL_CONTROL_FAILSAFE, UPDATE_PERIOD_US
from autopilot.mavlink.manual_control_receiver import sticks_from_manual_control
from autopilot.navigator.stick_shaping import superexpo
from commander_flight import STEPS_PER_S, Flight
from contract.hil_timing import SENSOR_PERIOD_US

JOYSTICK_PERIOD_US = 40_000            # 25 Hz
CFG = ManualConfig.defaults()
HOLD_S = 30.0
HOLD_RMS_LIMIT_M = 0.3                 # issue 10
VEL_REACH_FRACTION, VEL_REACH_WITHIN_S = 0.95, 4.0   # a full-stick step reaches 95 % of MPC_VEL_MANUAL within 4 s
ALT_HOLD_S, ALT_HOLD_LIMIT_M = 10.0, 0.3   # ALTCTL centred throttle: height change in 10 s (truth)
TILT_ERROR_LIMIT_DEG = 1.5             # steady pitch against |stick| MPC_MAN_TILT_MAX
ACRO_STICK = 0.5
ACRO_RATE_ERROR_FRACTION = 0.1         # mean roll rate within 10 % of the commanded one
ACRO_FULL_REACH_FRACTION = 0.95        # full roll stick: 95 % of MC_ACRO_R_MAX (720 deg/s, not MC_ROLLRATE_MAX 220)
ACRO_FULL_CLIMB_S = 3.0                # full throttle in POSCTL first: height for the flip
ACRO_FLIP_RELEASE_DEG = 285.0          # the stick centred after this much roll: the rate stops near 360
# reach time against the airframe's least (acro_least_reach_s: no motor lag, all the torque at once):
# measured 0.216 s for 0.117 s (1.85x: the rotors' lag and the rate loop's rise)
ACRO_FULL_REACH_WITHIN = 2.5
ACRO_FLIP_HEIGHT_LOSS_M = 6.0          # the flip's fall (~1 s with the thrust partly downward) plus POSCTL's braking
ACRO_FULL_OVERSHOOT = 1.05             # peak within 5 % over MC_ACRO_R_MAX (measured 696.6 deg/s: none)
LOSS_BOUND_S = CFG.com_rc_loss_t + UPDATE_PERIOD_US * 1e-6 + SENSOR_PERIOD_US * 1e-6


class Joystick:
    """MANUAL_CONTROL fields (x pitch, y roll, z throttle 0..1000, r yaw) sent every JOYSTICK_PERIOD_US."""

    def __init__(self, flight: Flight) -> None:
        self.f = flight
        self.x, self.y, self.z, self.r = 0, 0, 500, 0
        self.sending = True
        self.last_sent_us = -1

    def set(self, x=0, y=0, z=500, r=0) -> None:
        self.x, self.y, self.z, self.r = x, y, z, r

    def step(self) -> None:
        f = self.f
        if self.sending and f.loop.t_us % JOYSTICK_PERIOD_US == 0:
            sticks, _ = sticks_from_manual_control(self.x, self.y, self.z, self.r)
            assert f.cmd.note_manual_control(sticks, f.loop.t_us, ("test", 255, 190))
            self.last_sent_us = f.loop.t_us
        f.step()

    def run(self, seconds: float, until=None) -> float:
        t0 = self.f.t_s
        while self.f.t_s - t0 < seconds and not (until is not None and until()):
            self.step()
        return self.f.t_s - t0


def new_flight() -> tuple[Flight, Joystick]:
    box = {}
    f = Flight(wall_clock=lambda: box["f"].loop.t_us * 1e-6)
    box["f"] = f
    f.wait_ready()
    return f, Joystick(f)


def _truth_pitch_deg(f: Flight) -> float:
    w, x, y, z = f.loop.truth().q_ned_frd
    return math.degrees(math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x)))))


@dataclass(frozen=True)
class ManualFigures:
    takeoff_alt_m: float
    hold_rms_m: float                  # truth 3D distance from the start of the hold, RMS over HOLD_S
    vel_reach_s: float                 # full pitch stick -> 95 % of MPC_VEL_MANUAL (truth, north)
    vel_after_6_s_m_s: float
    stop_speed_m_s: float              # 6 s after the stick is centred
    altctl_alt_change_m: float         # truth, ALT_HOLD_S of centred throttle in ALTCTL
    tilt_half_deg: float               # truth pitch, mean over 0.5 s after 1 s of half / full stick
    tilt_full_deg: float
    acro_roll_rate_deg_s: float        # truth body roll rate, mean over 0.4 s after 0.2 s of ACRO_STICK
    acro_full_reach_s: float           # full roll stick -> truth roll rate at ACRO_FULL_REACH_FRACTION MC_ACRO_R_MAX
    acro_full_peak_deg_s: float        # the highest truth roll rate of that step
    acro_full_start_alt_m: float       # truth height when the full-stick step began
    acro_height_lost_m: float          # truth height lost from the full-stick step to level again
    loss_reaction_s: float             # last MANUAL_CONTROL -> AUTO.RTL
    loss_failsafe: str | None

    def report(self) -> str:
        return (f"takeoff to {self.takeoff_alt_m:.2f} m; POSCTL hold {self.hold_rms_m:.3f} m RMS over {HOLD_S:.0f} s; "
                f"full stick: {VEL_REACH_FRACTION * CFG.mpc_vel_manual:.1f} m/s in {self.vel_reach_s:.2f} s, "
                f"{self.vel_after_6_s_m_s:.2f} m/s after 6 s; centred: {self.stop_speed_m_s:.3f} m/s 6 s later; "
                f"ALTCTL height change {self.altctl_alt_change_m:+.3f} m in {ALT_HOLD_S:.0f} s; STABILIZED pitch "
                f"{self.tilt_half_deg:.2f} deg (half stick) {self.tilt_full_deg:.2f} deg (full); ACRO roll rate "
                f"{self.acro_roll_rate_deg_s:.1f} deg/s (half stick), full stick {ACRO_FULL_REACH_FRACTION:.0%} of "
                f"{CFG.mc_acro_r_max:.0f} deg/s in {self.acro_full_reach_s:.3f} s (airframe's least "
                f"{acro_least_reach_s():.3f} s), peak {self.acro_full_peak_deg_s:.1f} deg/s, "
                f"{self.acro_height_lost_m:.2f} m lost from {self.acro_full_start_alt_m:.2f} m; loss -> AUTO.RTL {self.loss_reaction_s:.3f} s after the "
                f"last sample (bound {LOSS_BOUND_S:.3f} s), failsafe {self.loss_failsafe!r}")


@lru_cache(maxsize=1)
def manual_flight() -> ManualFigures:
    f, joy = new_flight()
    joy.run(0.2)
    assert f.cmd.request_mode(MAIN_POSCTL).ok, f.log[-3:]
    joy.set(z=0)
    joy.run(0.1)
    assert f.cmd.request_arm().ok, f.log[-3:]
    joy.set(z=900)
    joy.run(3.0)
    joy.set()
    joy.run(5.0)
    takeoff_alt = f.alt_m
    p0 = f.loop.truth().pos_ned_m.copy()
    errors = []
    for _ in range(int(HOLD_S * STEPS_PER_S)):
        joy.step()
        errors.append(np.linalg.norm(f.loop.truth().pos_ned_m - p0))
    hold_rms = float(np.sqrt(np.mean(np.square(errors))))

    joy.set(x=1000)
    reach = joy.run(6.0, until=lambda: f.loop.truth().vel_ned_m_s[0] >= VEL_REACH_FRACTION * CFG.mpc_vel_manual)
    joy.run(6.0 - reach)
    vel_6 = float(f.loop.truth().vel_ned_m_s[0])
    joy.set()
    joy.run(6.0)
    stop_speed = float(np.linalg.norm(f.loop.truth().vel_ned_m_s))

    assert f.cmd.request_mode(MAIN_ALTCTL).ok, f.log[-3:]
    joy.run(1.0)
    alt0 = f.alt_m
    joy.run(ALT_HOLD_S)
    alt_change = f.alt_m - alt0

    assert f.cmd.request_mode(MAIN_STABILIZED).ok, f.log[-3:]
    tilts = []
    for x in (500, 1000):
        joy.set(x=x)
        joy.run(1.0)
        samples = []
        for _ in range(int(0.5 * STEPS_PER_S)):
            joy.step()
            samples.append(_truth_pitch_deg(f))
        tilts.append(float(np.mean(samples)))
        joy.set()
        joy.run(2.0)

    assert f.cmd.request_mode(MAIN_ACRO).ok, f.log[-3:]
    joy.set(y=int(ACRO_STICK * 1000))
    joy.run(0.2)
    rates = []
    for _ in range(int(0.4 * STEPS_PER_S)):
        joy.step()
        rates.append(math.degrees(f.loop.truth().omega_frd_rad_s[0]))
    joy.set()
    assert f.cmd.request_mode(MAIN_STABILIZED).ok, f.log[-3:]   # level again
    joy.run(3.0)
    full_reach, full_peak, full_start_alt, height_lost = _acro_full_roll_stick(f, joy)
    assert f.cmd.request_mode(MAIN_POSCTL).ok, f.log[-3:]
    joy.run(3.0)

    joy.sending = False
    joy.run(5.0, until=lambda: f.cmd.mode_name == "AUTO.RTL")
    reaction = (f.loop.t_us - joy.last_sent_us) * 1e-6
    return ManualFigures(takeoff_alt, hold_rms, reach, vel_6, stop_speed, alt_change, tilts[0], tilts[1],
                         float(np.mean(rates)), full_reach, full_peak, full_start_alt, height_lost, reaction, f.cmd.status.failsafe)


def _acro_full_roll_stick(f: Flight, joy: Joystick) -> tuple[float, float, float, float]:
    """Climb ACRO_FULL_CLIMB_S in POSCTL, then a flip in ACRO: full roll stick until the roll rate
    reaches ACRO_FULL_REACH_FRACTION of MC_ACRO_R_MAX and on until the vehicle has turned
    ACRO_FLIP_RELEASE_DEG (at most 1 s more), centred sticks (the rate stops within the rest of the
    turn), then POSCTL: the time to reach, the peak rate, the height at the step and the most height
    lost from the step until POSCTL has stopped the descent (truth; STABILIZED's hover throttle would
    not stop it: only drag slows a descent there)."""
    assert f.cmd.request_mode(MAIN_POSCTL).ok, f.log[-3:]
    joy.set(z=1000)
    joy.run(ACRO_FULL_CLIMB_S)
    joy.set()
    joy.run(3.0)
    alt0 = f.alt_m
    assert f.cmd.request_mode(MAIN_ACRO).ok, f.log[-3:]
    joy.set(y=1000)
    seen = {"peak_deg_s": 0.0, "turned_deg": 0.0}

    def roll_rate_deg_s() -> float:
        rate = math.degrees(f.loop.truth().omega_frd_rad_s[0])
        seen["peak_deg_s"] = max(seen["peak_deg_s"], rate)
        seen["turned_deg"] += rate * SENSOR_PERIOD_US * 1e-6
        return rate
    reach = joy.run(1.0, until=lambda: roll_rate_deg_s() >= ACRO_FULL_REACH_FRACTION * CFG.mc_acro_r_max)
    joy.run(1.0, until=lambda: roll_rate_deg_s() and seen["turned_deg"] >= ACRO_FLIP_RELEASE_DEG)
    joy.set()
    joy.run(0.3, until=lambda: roll_rate_deg_s() < 0.0)
    assert f.cmd.request_mode(MAIN_POSCTL).ok, f.log[-3:]     # brakes the descent the flip built up
    lowest_m = f.alt_m
    for _ in range(int(4.0 * STEPS_PER_S)):
        joy.step()
        lowest_m = min(lowest_m, f.alt_m)
    return reach, seen["peak_deg_s"], alt0, alt0 - lowest_m


@lru_cache(maxsize=1)
def acro_least_reach_s() -> float:
    """The least time quad_x needs from rest to ACRO_FULL_REACH_FRACTION MC_ACRO_R_MAX about its roll
    axis: the rate over the largest roll acceleration its rotors give at ACRO's centred-throttle
    collective (0.5: each rotor's thrust fraction can move by 0.5 either way), B row 0 the roll
    torque per thrust fraction (control/allocation.py), no motor lag."""
    airframe = load_autopilot_airframe("quad_x")
    allocator = Allocator(airframe)
    b_roll_nm = allocator.effectiveness()[0, :allocator.n_rotors]
    alpha_max_rad_s2 = 0.5 * float(np.sum(np.abs(b_roll_nm))) / airframe.inertia_frd_kg_m2[0][0]
    return math.radians(ACRO_FULL_REACH_FRACTION * CFG.mc_acro_r_max) / alpha_max_rad_s2


def test_posctl_centred_sticks_hold_position_within_0_3_m_rms():
    figures = manual_flight()
    print(figures.report())
    assert figures.takeoff_alt_m > 3.0, figures.report()
    assert figures.hold_rms_m <= HOLD_RMS_LIMIT_M, figures.report()


def test_posctl_full_stick_reaches_mpc_vel_manual_and_centred_stops():
    figures = manual_flight()
    assert figures.vel_reach_s <= VEL_REACH_WITHIN_S, figures.report()
    assert figures.vel_after_6_s_m_s <= CFG.mpc_vel_manual * 1.05, figures.report()
    assert figures.stop_speed_m_s <= 0.3, figures.report()


def test_altctl_centred_throttle_holds_altitude():
    figures = manual_flight()
    assert abs(figures.altctl_alt_change_m) <= ALT_HOLD_LIMIT_M, figures.report()


def test_stabilized_tilt_follows_the_stick_to_mpc_man_tilt_max():
    figures = manual_flight()
    # forward stick: nose down (negative pitch), |stick| MPC_MAN_TILT_MAX
    assert abs(figures.tilt_half_deg + 0.5 * CFG.mpc_man_tilt_max) <= TILT_ERROR_LIMIT_DEG, figures.report()
    assert abs(figures.tilt_full_deg + CFG.mpc_man_tilt_max) <= TILT_ERROR_LIMIT_DEG, figures.report()


def test_acro_roll_rate_follows_the_stick():
    figures = manual_flight()
    expected = superexpo(ACRO_STICK, CFG.mc_acro_expo, CFG.mc_acro_supexpo) * CFG.mc_acro_r_max
    assert abs(figures.acro_roll_rate_deg_s - expected) <= ACRO_RATE_ERROR_FRACTION * expected, \
        f"expected {expected:.1f} deg/s; {figures.report()}"


def test_acro_full_roll_stick_reaches_mc_acro_r_max_as_fast_as_the_airframe_allows():
    figures = manual_flight()
    print(figures.report())
    assert figures.acro_full_reach_s <= ACRO_FULL_REACH_WITHIN * acro_least_reach_s(), figures.report()
    assert figures.acro_full_peak_deg_s <= ACRO_FULL_OVERSHOOT * CFG.mc_acro_r_max, figures.report()
    assert figures.acro_height_lost_m <= ACRO_FLIP_HEIGHT_LOSS_M, figures.report()


def test_rc_loss_runs_nav_rcl_act_within_com_rc_loss_t_and_one_commander_period():
    figures = manual_flight()
    assert figures.loss_reaction_s <= LOSS_BOUND_S, figures.report()
    assert figures.loss_reaction_s >= CFG.com_rc_loss_t, figures.report()
    assert figures.loss_failsafe == MANUAL_CONTROL_FAILSAFE, figures.report()


def test_moving_the_sticks_in_hold_takes_over_to_posctl():
    f, joy = new_flight()
    joy.run(0.2)
    assert f.cmd.request_arm().ok and f.cmd.request_takeoff_above_home(5.0).ok, f.log[-3:]
    joy.run(20.0, until=lambda: f.cmd.mode_name == "AUTO.LOITER" and f.alt_m > 4.0)
    joy.run(2.0)
    assert f.cmd.mode_name == "AUTO.LOITER", f.log[-5:]
    joy.set(y=200)                                 # 20 % of half the range: below COM_RC_STICK_OV 30 %
    joy.run(1.0)
    assert f.cmd.mode_name == "AUTO.LOITER", f"a 20 % stick took over: {f.log[-5:]}"
    moved_at = f.t_s
    joy.set(y=400)
    joy.run(1.0, until=lambda: f.cmd.mode_name == "POSCTL")
    assert f.cmd.mode_name == "POSCTL", f.log[-5:]
    assert f.event_time("Pilot took over using sticks", moved_at) is not None, f.log[-5:]
    joy.run(2.0)
    assert f.loop.truth().vel_ned_m_s[1] > 0.5, f"POSCTL flies the roll stick east: {f.loop.truth().vel_ned_m_s}"
