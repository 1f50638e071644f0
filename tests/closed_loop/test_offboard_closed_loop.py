"""OFFBOARD flown closed loop (commander + navigator + real flight core on the simulator's physics
and sensors, default noise, in process): a companion streams SET_POSITION_TARGET_LOCAL_NED /
SET_ATTITUDE_TARGET at 20 Hz of simulation time (MAVSDK's rate), each read as PX4's receiver reads
it (autopilot/mavlink/offboard_messages.py) and handed to the commander.

One flight, quad_x: offboard takeoff to 5 m; position setpoints at the four corners of a 5 m
square, each reached within 0.3 m within 10 s (issue 10's bound; PX4's own offboard test,
integrationtests/python_src/px4_it/mavros/mavros_offboard_posctl_test.py, asks 1 m within 30 s on
50 m legs, mode set to OFFBOARD before arming as here); a velocity setpoint (tracked within
0.2 m/s RMS in steady state); body-frame velocity with a yaw rate; an attitude setpoint (5 deg of
roll) held with hover thrust; body rates (a yaw rate); an acceleration setpoint (1 m/s^2 north,
no velocity feedback: flown as the setpoint less the airframe's drag); then the stream stops: COM_OBL_RC_ACT's
default, Position, without sticks (PX4's fallback chain: Hold, commander/offboard_loss.py), within
COM_OF_LOSS_T + one commander period. A second flight: a velocity setpoint through
GF_MAX_HOR_DIST, the geofence still acting in OFFBOARD. Judged by ground truth (the estimate's
frame maps onto the truth's by the offset at arming).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.px4_modes import MAIN_OFFBOARD
from autopilot.commander.state_machine import UPDATE_PERIOD_US
from autopilot.mavlink import offboard_messages as om
from commander_flight import STEPS_PER_S, Flight
from contract.physical_constants import STANDARD_GRAVITY_M_S2
from offboard_masks import ACC_ONLY, POS_ONLY, VEL_BODY_YAWRATE, VEL_ONLY
from sitl.airframe import load_airframe

M = mavlink
STREAM_PERIOD_US = 50_000          # 20 Hz, MAVSDK's offboard send rate
ALT_M = 5.0
SQUARE_M = 5.0
CORNERS_NE_M = ((SQUARE_M, 0.0), (SQUARE_M, SQUARE_M), (0.0, SQUARE_M), (0.0, 0.0))
REACH_M, REACH_WITHIN_S = 0.3, 10.0                    # issue 10 (PX4's offboard test: 1 m, 30 s)
VELOCITY_NED_M_S = (2.0, 1.0, 0.0)
VELOCITY_RMS_LIMIT_M_S = 0.2
ROLL_SP_DEG = 5.0
ATTITUDE_ERROR_LIMIT_DEG = 1.0     # steady state, the rate loop's integrators trimmed
YAW_RATE_SP_DEG_S = 30.0
YAW_RATE_ERROR_LIMIT_DEG_S = 3.0
ACCEL_SP_NED_M_S2 = (1.0, 0.0, 0.0)   # from a hover at rest, for ACCEL_FLY_S
ACCEL_FLY_S, ACCEL_SETTLE_S = 2.0, 0.5  # the slope is fitted once the tilt is there (~0.2 s)
# Flown without velocity feedback, the acceleration is the setpoint less the airframe's drag
# (_drag_m_s2) and what the estimator's tilt error makes of gravity: ~0.2 deg after the turns of
# this flight (docs/flight_stack.md), 0.03 m/s^2. Bound: 10 % of the setpoint. Measured 0.030 m/s^2
# (seeds 2-4: 0.047-0.074); with the velocity PID's D term still acting on such an axis (taking
# 1/(1 + MPC_XY_VEL_D_ACC) of it) it was 0.150.
ACCEL_ERROR_LIMIT_M_S2 = 0.1
RATES_IGNORED = 7                  # ATTITUDE_TARGET_TYPEMASK body roll, pitch, yaw rates ignored
SIM_AIRFRAME = load_airframe("quad_x")


def position_msg(ned_m, yaw_rad=0.0):
    return M.MAVLink_set_position_target_local_ned_message(0, 1, 1, M.MAV_FRAME_LOCAL_NED, POS_ONLY, *ned_m, 0, 0, 0,
                                                           0, 0, 0, yaw_rad, 0)


def velocity_msg(v_ned, yaw_rad=0.0, frame=M.MAV_FRAME_LOCAL_NED, yaw_rate=None):
    mask = VEL_BODY_YAWRATE if yaw_rate is not None else VEL_ONLY
    return M.MAVLink_set_position_target_local_ned_message(0, 1, 1, frame, mask, 0, 0, 0, *v_ned, 0, 0, 0,
                                                           yaw_rad, yaw_rate or 0.0)


def acceleration_msg(a_ned):
    """As MAVSDK's set_acceleration_ned: the heading held."""
    return M.MAVLink_set_position_target_local_ned_message(0, 1, 1, M.MAV_FRAME_LOCAL_NED, ACC_ONLY, 0, 0, 0, 0, 0, 0,
                                                           *a_ned, 0, 0)


def attitude_msg(roll_rad, thrust):
    q = [math.cos(roll_rad / 2), math.sin(roll_rad / 2), 0.0, 0.0]
    return M.MAVLink_set_attitude_target_message(0, 1, 1, RATES_IGNORED, q, 0, 0, 0, thrust)


def rates_msg(rates_frd_rad_s, thrust):
    return M.MAVLink_set_attitude_target_message(0, 1, 1, M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE, [1, 0, 0, 0],
                                                 *rates_frd_rad_s, thrust)


class Companion:
    """Streams one message at 20 Hz of sim time into the flight's commander, decoded as PX4 does."""

    def __init__(self, flight: Flight) -> None:
        self.f = flight
        self.last_sent_s = math.nan

    def send(self, msg) -> None:
        est = self.f.loop.core.state
        if msg.get_type() == om.ATTITUDE:
            setpoint = om.from_attitude_target(msg)
        else:
            setpoint = om.from_local_ned(msg, est.yaw_rad, est.q_ned_frd)
        assert not isinstance(setpoint, om.Rejected), setpoint
        self.f.cmd.note_offboard_setpoint(setpoint, self.f.loop.t_us)
        self.last_sent_s = self.f.t_s

    def fly(self, msg, seconds: float, until=None) -> float:
        """Stream msg for `seconds` (or until until() is true); returns the sim time flown."""
        t0 = self.f.t_s
        while self.f.t_s - t0 < seconds and not (until is not None and until()):
            if self.f.loop.t_us % STREAM_PERIOD_US == 0:
                self.send(msg)
            self.f.step()
        return self.f.t_s - t0


@dataclass(frozen=True)
class OffboardFigures:
    reach_s: tuple[float, ...]          # sim s from each corner's first setpoint to within REACH_M (truth)
    corner_error_m: tuple[float, ...]   # truth distance from the corner 10 s after its setpoint
    corner_nav_error_m: tuple[float, ...]  # |truth - estimate - offset| then: the estimator's drift in it
    velocity_rms_m_s: float             # truth velocity error RMS, last 5 s of 10 s at VELOCITY_NED_M_S
    body_velocity_rms_m_s: float        # the same, forward 1.5 m/s body frame while yawing 10 deg/s
    attitude_error_deg: float           # truth rotation error RMS to the roll setpoint, last 1 s of 2 s
    yaw_rate_error_deg_s: float         # truth yaw rate error RMS to the rate setpoint, last 1 s of 2 s
    accel_ned_m_s2: tuple[float, ...]   # truth acceleration (velocity slope) at ACCEL_SP_NED_M_S2, after ACCEL_SETTLE_S
    accel_expected_ned_m_s2: tuple[float, ...]   # the setpoint less the airframe's drag at the truth velocity
    loss_reaction_s: float              # last setpoint -> AUTO.LOITER (COM_OBL_RC_ACT 0, no sticks)
    drift_after_loss_m: float           # truth horizontal travel during 5 s of Hold after the loss

    def report(self) -> str:
        return (f"corners reached in {', '.join(f'{t:.2f}' for t in self.reach_s)} s (errors "
                f"{', '.join(f'{e:.3f}' for e in self.corner_error_m)} m, of which navigation error "
                f"{', '.join(f'{e:.3f}' for e in self.corner_nav_error_m)} m); velocity RMS error "
                f"{self.velocity_rms_m_s:.3f} m/s, body-frame {self.body_velocity_rms_m_s:.3f} m/s; attitude error "
                f"{self.attitude_error_deg:.2f} deg; yaw-rate error {self.yaw_rate_error_deg_s:.2f} deg/s; acceleration "
                f"{_vector(self.accel_ned_m_s2)} m/s^2 for {_vector(self.accel_expected_ned_m_s2)} (error "
                f"{self.accel_error_m_s2:.3f}); loss -> "
                f"AUTO.LOITER {self.loss_reaction_s:.3f} s after the last setpoint, then {self.drift_after_loss_m:.2f} m drift")

    @property
    def accel_error_m_s2(self) -> float:
        return float(np.linalg.norm(np.subtract(self.accel_ned_m_s2, self.accel_expected_ned_m_s2)))


def _vector(values) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"


def _truth_rows_since(f: Flight, t_s: float):
    t, pos, vel, _, _, _ = f.loop.log.arrays()
    keep = t >= t_s
    return t[keep], pos[keep], vel[keep]


def _fly() -> OffboardFigures:
    f = Flight()
    f.wait_ready()
    companion = Companion(f)
    home = np.array(f.cmd.home.pos_ned_m)                              # estimate frame
    companion.fly(position_msg(home + (0.0, 0.0, -ALT_M)), 0.2)
    assert f.cmd.request_mode(MAIN_OFFBOARD).ok and f.cmd.request_arm().ok, f.log[-3:]
    offset = f.loop.truth().pos_ned_m - f.loop.core.estimate.pos_ned_m   # truth = estimate + offset
    companion.fly(position_msg(home + (0.0, 0.0, -ALT_M)), 8.0)
    reach_s, corner_error, corner_nav_error = [], [], []
    for north, east in CORNERS_NE_M:
        target_est = home + (north, east, -ALT_M)
        target_truth = target_est + offset
        t0 = f.t_s
        companion.fly(position_msg(target_est), REACH_WITHIN_S,
                      until=lambda: np.linalg.norm(f.loop.truth().pos_ned_m - target_truth) <= REACH_M)
        reach_s.append(f.t_s - t0)
        companion.fly(position_msg(target_est), REACH_WITHIN_S - (f.t_s - t0))
        corner_error.append(float(np.linalg.norm(f.loop.truth().pos_ned_m - target_truth)))
        corner_nav_error.append(float(np.linalg.norm(f.loop.truth().pos_ned_m - f.loop.core.estimate.pos_ned_m - offset)))

    def velocity_rms(msg, v_ned_of_truth) -> float:
        companion.fly(msg, 5.0)
        t_start = f.t_s
        companion.fly(msg, 5.0)
        _, _, vel = _truth_rows_since(f, t_start)
        errors = vel - v_ned_of_truth
        return float(np.sqrt(np.mean(np.sum(errors ** 2, axis=1))))

    velocity = velocity_rms(velocity_msg(VELOCITY_NED_M_S), np.array(VELOCITY_NED_M_S))
    companion.fly(position_msg(f.loop.core.estimate.pos_ned_m.copy()), 5.0)   # stop and hold
    body = _body_velocity_rms(f, companion)

    hover = float(f.loop.core.params["MPC_THR_HOVER"]) / math.cos(math.radians(ROLL_SP_DEG))
    roll = math.radians(ROLL_SP_DEG)
    companion.fly(attitude_msg(roll, hover), 1.0)
    t_start = f.t_s
    errors_deg = []
    while f.t_s - t_start < 1.0:
        companion.fly(attitude_msg(roll, hover), 1.0 / STEPS_PER_S)
        q = f.loop.truth().q_ned_frd
        dot = abs(q[0] * math.cos(roll / 2) + q[1] * math.sin(roll / 2))   # |<q, q_sp>|
        errors_deg.append(math.degrees(2.0 * math.acos(min(1.0, dot))))
    attitude_error = float(np.sqrt(np.mean(np.square(errors_deg))))
    companion.fly(position_msg(f.loop.core.estimate.pos_ned_m.copy()), 6.0)

    yaw_rate = math.radians(YAW_RATE_SP_DEG_S)
    thrust = float(f.loop.core.params["MPC_THR_HOVER"])
    companion.fly(rates_msg((0.0, 0.0, yaw_rate), thrust), 1.0)
    rate_errors = []
    t_start = f.t_s
    while f.t_s - t_start < 1.0:
        companion.fly(rates_msg((0.0, 0.0, yaw_rate), thrust), 1.0 / STEPS_PER_S)
        rate_errors.append(math.degrees(f.loop.truth().omega_frd_rad_s[2] - yaw_rate))
    yaw_rate_error = float(np.sqrt(np.mean(np.square(rate_errors))))
    companion.fly(position_msg(f.loop.core.estimate.pos_ned_m.copy()), 6.0)
    accel, accel_expected = _acceleration_tracking(f, companion)

    last_s = companion.last_sent_s
    f.until(lambda: f.cmd.mode_name == "AUTO.LOITER", 5.0, "the offboard loss action (Position without sticks: Hold)")
    reaction = f.t_s - last_s
    start = f.loop.truth().pos_ned_m.copy()
    f.run(5.0)
    drift = float(np.hypot(*(f.loop.truth().pos_ned_m - start)[:2]))
    return OffboardFigures(tuple(reach_s), tuple(corner_error), tuple(corner_nav_error), velocity, body,
                           attitude_error, yaw_rate_error, accel, accel_expected, reaction, drift)


def _body_velocity_rms(f: Flight, companion: Companion) -> float:
    """Forward 1.5 m/s in the body frame while yawing at 10 deg/s: the truth velocity against the
    setpoint turned by the truth yaw (a circle of 8.6 m radius), RMS over the last 5 s of 10 s. (At
    20 deg/s it was 0.19 m/s: the velocity loop lags a vector turning at 0.5 m/s^2 without an
    acceleration feed-forward, as PX4's would.)"""
    forward, yaw_rate = 1.5, math.radians(10.0)
    msg = velocity_msg((forward, 0.0, 0.0), frame=M.MAV_FRAME_BODY_NED, yaw_rate=yaw_rate)
    companion.fly(msg, 5.0)
    errors = []
    t_start = f.t_s
    while f.t_s - t_start < 5.0:
        companion.fly(msg, 1.0 / STEPS_PER_S)
        truth = f.loop.truth()
        q = truth.q_ned_frd
        yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
        expected = np.array([forward * math.cos(yaw), forward * math.sin(yaw), 0.0])
        errors.append(np.sum((truth.vel_ned_m_s - expected) ** 2))
    companion.fly(position_msg(f.loop.core.estimate.pos_ned_m.copy()), 5.0)
    return float(np.sqrt(np.mean(errors)))


def _drag_m_s2(vel_ned_m_s: np.ndarray, acc_sp_ned_m_s2) -> np.ndarray:
    """The deceleration (NED m/s^2, per row of velocities; nose north, no wind) of the simulator's
    airframe flying acc_sp_ned_m_s2: its rotors' in-plane drag at hover speed, in the rotor plane
    (sitl/dynamics/rotor_drag.py: c |w| per rotor; the rotors' axis tilted as the acceleration
    asks, PX4 PositionControl::_accelerationControl), and its quadratic body drag."""
    af = SIM_AIRFRAME
    hover_w_rad_s = math.sqrt(af.mass_kg * STANDARD_GRAVITY_M_S2 / len(af.rotors) / af.rotors[0].kf_n_s2)
    rotor_n_s_m = sum(r.inplane_drag_n_s2_m for r in af.rotors) * hover_w_rad_s
    axis_ned = np.array([-acc_sp_ned_m_s2[0], -acc_sp_ned_m_s2[1], STANDARD_GRAVITY_M_S2])
    axis_ned /= np.linalg.norm(axis_ned)
    in_rotor_plane = np.eye(3) - np.outer(axis_ned, axis_ned)
    quadratic_n_s2_m2 = np.asarray(af.drag_quadratic_n_s2_m2)
    return (rotor_n_s_m * vel_ned_m_s @ in_rotor_plane
            + quadratic_n_s2_m2 * vel_ned_m_s * np.abs(vel_ned_m_s)) / af.mass_kg


def _acceleration_tracking(f: Flight, companion: Companion) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """ACCEL_SP_NED_M_S2 (every axis set, z 0: no vertical feedback either) for ACCEL_FLY_S from a
    hover: the truth velocity's slope after ACCEL_SETTLE_S, and the setpoint less the mean drag then;
    then a stop and hold."""
    t_start = f.t_s
    companion.fly(acceleration_msg(ACCEL_SP_NED_M_S2), ACCEL_FLY_S)
    t, _, vel = _truth_rows_since(f, t_start + ACCEL_SETTLE_S)
    slope = tuple(float(np.polyfit(t, vel[:, i], 1)[0]) for i in range(3))
    expected = tuple(float(v) for v in np.subtract(ACCEL_SP_NED_M_S2, np.mean(_drag_m_s2(vel, ACCEL_SP_NED_M_S2), axis=0)))
    companion.fly(position_msg(f.loop.core.estimate.pos_ned_m.copy()), 6.0)
    return slope, expected


@lru_cache(maxsize=None)
def flown() -> OffboardFigures:
    figures = _fly()
    print(f"\noffboard closed loop: {figures.report()}")
    return figures


def test_position_setpoints_reach_each_corner_of_a_5_m_square():
    f = flown()
    assert max(f.reach_s) < REACH_WITHIN_S, f.report()
    assert max(f.corner_error_m) <= REACH_M, f.report()


def test_velocity_setpoints_are_tracked_in_steady_state():
    f = flown()
    assert f.velocity_rms_m_s <= VELOCITY_RMS_LIMIT_M_S, f.report()
    assert f.body_velocity_rms_m_s <= VELOCITY_RMS_LIMIT_M_S, f.report()


def test_attitude_and_body_rate_setpoints_are_held():
    f = flown()
    assert f.attitude_error_deg <= ATTITUDE_ERROR_LIMIT_DEG, f.report()
    assert f.yaw_rate_error_deg_s <= YAW_RATE_ERROR_LIMIT_DEG_S, f.report()


def test_an_acceleration_setpoint_is_flown_as_the_setpoint_less_the_drag():
    f = flown()
    assert f.accel_error_m_s2 <= ACCEL_ERROR_LIMIT_M_S2, f.report()


def test_stream_loss_acts_within_com_of_loss_t_and_one_commander_period():
    f = flown()
    assert 1.0 <= f.loss_reaction_s <= 1.0 + UPDATE_PERIOD_US * 1e-6 + 1.0 / STEPS_PER_S, f.report()
    assert f.drift_after_loss_m <= 0.5, f.report()


def test_the_geofence_acts_in_offboard():
    f = Flight({"GF_MAX_HOR_DIST": 15.0, "GF_ACTION": 2})
    f.wait_ready()
    companion = Companion(f)
    home = np.array(f.cmd.home.pos_ned_m)
    companion.fly(position_msg(home + (0.0, 0.0, -ALT_M)), 0.2)
    assert f.cmd.request_mode(MAIN_OFFBOARD).ok and f.cmd.request_arm().ok
    companion.fly(position_msg(home + (0.0, 0.0, -ALT_M)), 8.0)
    companion.fly(velocity_msg((3.0, 0.0, 0.0)), 20.0, until=lambda: f.cmd.mode_name != "OFFBOARD")
    assert f.cmd.mode_name == "AUTO.LOITER", (f.cmd.mode_name, f.log[-4:])
    assert any(text.startswith("Geofence: exceeding maximum distance to Home") for _, text in f.log), f.log[-4:]
    companion.fly(velocity_msg((3.0, 0.0, 0.0)), 10.0)
    distance = float(np.hypot(*(f.loop.core.estimate.pos_ned_m - home)[:2]))
    print(f"\ngeofence in offboard: holding {distance:.2f} m from home (GF_MAX_HOR_DIST 15 m), mode {f.cmd.mode_name}")
    assert f.cmd.mode_name == "AUTO.LOITER" and distance < 15.0, "the stream does not pull it out of the fence's Hold"
