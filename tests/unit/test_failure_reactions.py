"""Unit tests of the failure reactions: the position-loss failsafe, the failure detector (attitude,
motors), the model-based motor detector, PX4's reaction choices, the allocation without a failed
rotor, the Descend task, and the bad-input cases (NaN rates, absurd parameters)."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from autopilot.airframe import load_autopilot_airframe
from autopilot.commander import position_loss as pl
from autopilot.commander.failure_detector import FailureDetector
from autopilot.commander.failure_reaction import (
    DISARM_EARLY, EARLY_TAKEOFF_US, TERMINATE, WARN_ONLY, attitude_failure_action, motor_failure_response,
)
from autopilot.commander.motor_failure_detector import MotorFailureDetector
from autopilot.commander.params import CBRK_FLIGHTTERM_KEY, PARAMS
from autopilot.commander.px4_modes import MAIN_AUTO, MAIN_OFFBOARD, SUB_AUTO_LOITER, SUB_AUTO_MISSION
from autopilot.control.allocation import Allocator
from autopilot.navigator.descend import DescendTask
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from commander_fakes import healthy_flags

HOLD = (MAIN_AUTO, SUB_AUTO_LOITER)
LOST = healthy_flags(position_xy_ok=False, position_ok=False)
LOST_ALL = healthy_flags(position_xy_ok=False, position_z_ok=False, position_ok=False)
STEP_US = 20_000


# ------------------------------------------------------------------ position loss
def _run_loss(flags, mode=HOLD, armed=True, flying=True, seconds=3.0, delay_s=1.0, start_us=0):
    fs = pl.PositionLossFailsafe()
    changes = []
    for k in range(int(seconds * 1e6 / STEP_US)):
        t = start_us + k * STEP_US
        change = fs.update(t, flags, mode, armed, flying, delay_s)
        if change is not None:
            changes.append((t, change))
    return fs, changes


def test_position_loss_descends_after_com_pos_fs_delay_and_not_before():
    fs, changes = _run_loss(LOST, delay_s=1.0)
    assert changes == [(1_000_000, pl.DESCEND)], changes
    assert fs.active and fs.intended_mode == HOLD


def test_position_and_altitude_loss_terminates():
    _, changes = _run_loss(LOST_ALL)
    assert [c for _, c in changes] == [pl.TERMINATE], changes


@pytest.mark.parametrize("armed, flying, mode", [(False, False, HOLD), (True, False, HOLD),
                                                 (True, True, (MAIN_OFFBOARD, 0))])
def test_no_descend_disarmed_landed_or_in_offboard(armed, flying, mode):
    _, changes = _run_loss(LOST, mode=mode, armed=armed, flying=flying)
    assert changes == [], f"armed {armed} flying {flying} mode {mode}: {changes}"


def test_regained_position_clears_the_fallback():
    fs, _ = _run_loss(LOST, mode=(MAIN_AUTO, SUB_AUTO_MISSION))
    assert fs.update(4_000_000, healthy_flags(), (MAIN_AUTO, 6), True, True, 1.0) == pl.REGAINED
    assert not fs.active and fs.intended_mode == (MAIN_AUTO, SUB_AUTO_MISSION)
    assert fs.update(4_020_000, healthy_flags(), HOLD, True, True, 1.0) is None


def test_a_short_position_dropout_is_forgiven():
    fs = pl.PositionLossFailsafe()
    for k in range(40):                                  # 0.8 s invalid, then valid: under 1 s
        assert fs.update(k * STEP_US, LOST, HOLD, True, True, 1.0) is None
    assert fs.update(40 * STEP_US, healthy_flags(), HOLD, True, True, 1.0) is None
    _, changes = _run_loss(LOST, seconds=0.98, start_us=41 * STEP_US)
    assert changes == [], changes


# ------------------------------------------------------------------ attitude failure
def _cfg(**kw):
    base = dict(fd_fail_r=60, fd_fail_p=60, fd_fail_r_ttri=0.3, fd_fail_p_ttri=0.3)
    base.update(kw)
    return SimpleNamespace(**base)


def _tilt_for(fd, seconds, roll_deg, pitch_deg=0.0, armed=True, cfg=None, t0=0):
    cfg = cfg or _cfg()
    first = None
    for k in range(int(seconds * 1e6 / STEP_US) + 1):
        t = t0 + k * STEP_US
        if fd.update_attitude(t, armed, math.radians(roll_deg), math.radians(pitch_deg), cfg) and first is None:
            first = t - t0
    return first


def test_attitude_failure_after_fd_fail_r_ttri_and_not_before():
    fd = FailureDetector()
    first = _tilt_for(fd, 1.0, roll_deg=70.0)
    assert first == 300_000, f"roll failure after {first} us, want FD_FAIL_R_TTRI 0.3 s"
    assert fd.roll_failure and not fd.pitch_failure and fd.describe() == "roll"


def test_attitude_failure_pitch_own_trigger_time_and_falls_at_once():
    fd = FailureDetector()
    first = _tilt_for(fd, 1.0, roll_deg=0.0, pitch_deg=-65.0, cfg=_cfg(fd_fail_p_ttri=0.5))
    assert first == 500_000, first
    assert not fd.update_attitude(2_000_000, True, 0.0, 0.0, _cfg()), "the flag falls when the tilt does"


@pytest.mark.parametrize("roll_deg, armed, limit", [(59.0, True, 60), (80.0, False, 60), (80.0, True, 0)])
def test_no_attitude_failure_within_limit_disarmed_or_disabled(roll_deg, armed, limit):
    fd = FailureDetector()
    assert _tilt_for(fd, 2.0, roll_deg, armed=armed, cfg=_cfg(fd_fail_r=limit)) is None


def test_nan_attitude_never_triggers():
    fd = FailureDetector()
    for k in range(100):
        assert not fd.update_attitude(k * STEP_US, True, math.nan, math.nan, _cfg())


@pytest.mark.parametrize("since_arming_us, cbrk, action", [
    (EARLY_TAKEOFF_US - 1, 0, DISARM_EARLY), (EARLY_TAKEOFF_US, 0, TERMINATE),
    (EARLY_TAKEOFF_US, CBRK_FLIGHTTERM_KEY, WARN_ONLY)])
def test_attitude_failure_action_as_px4(since_arming_us, cbrk, action):
    assert attitude_failure_action(since_arming_us, cbrk) == action


@pytest.mark.parametrize("value, response", [(0, WARN_ONLY), (1, "hold"), (2, "land"), (3, "return"),
                                             (4, TERMINATE), (9, WARN_ONLY)])
def test_motor_failure_response_com_act_fail_act(value, response):
    assert motor_failure_response(value) == response


def test_motor_mask_reported_or_detected_and_gated_by_fd_act_en():
    fd = FailureDetector()
    assert fd.update_motors(0b0100, 0, True) == 0b0100
    assert fd.update_motors(0b0100, 0b0001, True) == 0b0001 and fd.motor_failure_mask == 0b0101
    assert fd.update_motors(0b0100, 0b0001, False) == 0 and fd.motor_failure_mask == 0


# ------------------------------------------------------------------ model-based motor detector
def _hover_detector(airframe="quad_x"):
    af = load_autopilot_airframe(airframe)
    alloc = Allocator(af)
    b = alloc.effectiveness()[0:3, :alloc.n_rotors]
    return MotorFailureDetector(b, af.inertia_frd_kg_m2), b, af.inertia_frd_kg_m2, alloc.hover_eta.copy()


def _fly_detector(det, b, inertia, eta_cmd, actual_eta, seconds, noise=0.0, seed=1, thr=0.2, ttri=0.2):
    """Integrate the rigid body with the thrust fractions actual_eta while the detector believes
    eta_cmd; returns the time of the verdict (s) or None."""
    rng = np.random.default_rng(seed)
    omega = np.zeros(3)
    inv = np.linalg.inv(inertia)
    for k in range(int(seconds * 50)):
        t = k * STEP_US
        if det.update(t, omega + rng.normal(0.0, noise, 3), eta_cmd, True, thr, ttri):
            return t / 1e6
        torque = b @ actual_eta
        for _ in range(20):                     # 1 ms substeps
            omega = omega + 0.001 * (inv @ (torque - np.cross(omega, inertia @ omega)))
    return None


@pytest.mark.parametrize("motor", [0, 1, 2, 3])
def test_detector_names_the_stopped_motor_within_its_trigger_time(motor):
    det, b, inertia, eta = _hover_detector()
    actual = eta.copy()
    actual[motor] = 0.0
    t = _fly_detector(det, b, inertia, eta, actual, 1.0, noise=0.003)
    assert t is not None and t <= 0.2 + 3 * 0.02 + 0.06, f"motor {motor}: verdict at {t} s"
    assert det.failed_mask == 1 << motor, f"named {det.failed_mask:b}, want motor {motor}"


def test_detector_no_false_alarm_in_balanced_flight_with_gyro_noise():
    det, b, inertia, eta = _hover_detector("hex_x")
    assert _fly_detector(det, b, inertia, eta, eta, 10.0, noise=0.01) is None
    assert det.failed_mask == 0, f"max missing fraction {det.missing_fraction.max():.3f}"


def test_detector_ignores_a_weak_motor_below_threshold():
    det, b, inertia, eta = _hover_detector()
    actual = eta.copy()
    actual[1] *= 0.8                 # 20 % of the hover 0.53: 0.11 of the maximum missing, under 0.2
    assert _fly_detector(det, b, inertia, eta, actual, 1.0) is None


def test_detector_nan_rates_neither_crash_nor_trigger():
    det, _, _, eta = _hover_detector()
    for k in range(100):
        assert det.update(k * STEP_US, np.full(3, np.nan), eta, True, 0.2, 0.2) == 0
    assert np.all(np.isfinite(det.residual_frd_nm))


def test_detector_sleeps_on_the_ground():
    det, b, inertia, eta = _hover_detector()
    for k in range(100):
        assert det.update(k * STEP_US, np.array([0.0, 0.0, 5.0 * k]), eta, False, 0.2, 0.2) == 0


# ------------------------------------------------------------------ allocation without a rotor
@pytest.mark.parametrize("airframe, rotor", [("hex_x", r) for r in range(6)] + [("quad_x", 0)])
def test_allocation_without_a_failed_rotor_keeps_roll_pitch_thrust(airframe, rotor):
    alloc = Allocator(load_autopilot_airframe(airframe))
    alloc.set_failed_rotors([rotor])
    demand = np.array([0.05, -0.03, 0.0, 0.3 * alloc.thrust_max_n])   # N m, N: within what is left
    alloc.allocate(demand)
    assert alloc.eta[rotor] == 0.0 and alloc.motor_u[rotor] == 0.0, alloc.eta
    assert np.allclose(alloc.achieved[[0, 1, 3]], demand[[0, 1, 3]], atol=1e-6), \
        f"achieved {alloc.achieved} for {demand} without rotor {rotor}"
    assert alloc.yaw_given_up, "neither a quad nor a PNPNPN hex hovers torque-free without a rotor"
    alloc.set_failed_rotors(())
    alloc.allocate(demand)
    assert not alloc.yaw_given_up and alloc.eta[rotor] > 0.0


# ------------------------------------------------------------------ Descend
def test_descend_is_level_at_land_speed_then_idle_at_contact():
    task = DescendTask(Track(), SetpointWriter())
    task.start(0.5)
    sp = task.fly(0.7, 0.1, False, False)
    assert np.all(np.isnan(sp.pos_ned_m)) and np.isnan(sp.vel_ned_m_s[0]) and np.isnan(sp.vel_ned_m_s[1])
    assert sp.acc_ned_m_s2[0] == 0.0 and sp.acc_ned_m_s2[1] == 0.0, "level: zero horizontal acceleration"
    assert sp.vel_ned_m_s[2] == 0.7 and sp.yaw_rad == 0.5
    sp = task.fly(0.7, math.nan, False, False)
    assert math.isnan(sp.vel_ned_m_s[2]) and sp.acc_ned_m_s2[2] == pytest.approx(0.15)
    assert task.fly(0.7, 0.1, True, False).idle


# ------------------------------------------------------------------ bad parameter values
NEW_PARAMS = ("FD_FAIL_R_TTRI", "FD_FAIL_P_TTRI", "CBRK_FLIGHTTERM", "FD_ACT_EN", "FD_MOT_RES_THR",
              "FD_MOT_RES_TTRI", "COM_POS_FS_DELAY", "COM_ACT_FAIL_ACT", "CA_FAILURE_MODE")


@pytest.mark.parametrize("name", NEW_PARAMS)
def test_absurd_values_are_outside_the_ranges(name):
    d = next(p for p in PARAMS if p.name == name)
    for bad in (math.nan, -1.0, d.maximum + 1.0, math.inf):
        assert not (d.minimum <= bad <= d.maximum), f"{name} accepts {bad}"
    assert d.minimum <= d.default <= d.maximum


def test_imu_loss_needs_a_second_without_a_healthy_sample():
    from autopilot.commander.failure_reaction import IMU_LOSS_TIMEOUT_US, ImuLossWatch
    watch, bad = ImuLossWatch(), healthy_flags(gyro_ok=False, accel_ok=False)
    assert not watch.lost(0, bad) and not watch.lost(20_000, healthy_flags()), "one bad sample is not a loss"
    for t in range(40_000, 40_000 + IMU_LOSS_TIMEOUT_US, STEP_US):
        assert not watch.lost(t, bad), t
    assert watch.lost(40_000 + IMU_LOSS_TIMEOUT_US, bad)
