"""Control cascade stages: sign conventions, limits, attitude from thrust, attitude error,
rate PID with integrator limit and D on measurement."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import attitude_control as att
from autopilot.control import position_control as pos
from autopilot.control import rate_control as rc
from autopilot.estimator.attitude_filter import euler_to_quat, quat_to_dcm

G = 9.80665


def position_gains(**over) -> np.ndarray:
    g = np.zeros(pos.G_SIZE)
    values = {pos.G_XY_P: 0.95, pos.G_Z_P: 1.0, pos.G_XY_VEL_P: 1.8, pos.G_XY_VEL_I: 0.4, pos.G_XY_VEL_D: 0.2,
              pos.G_Z_VEL_P: 4.0, pos.G_Z_VEL_I: 2.0, pos.G_Z_VEL_D: 0.0, pos.G_VEL_MAX_XY: 12.0,
              pos.G_VEL_MAX_UP: 3.0, pos.G_VEL_MAX_DN: 1.5, pos.G_TILT_MAX_RAD: math.radians(45.0),
              pos.G_THR_MIN: 0.12, pos.G_THR_MAX: 1.0, pos.G_THR_HOVER: 0.5}
    values.update(over)
    for k, v in values.items():
        g[k] = v
    return g


def setpoint(pos_ned=(math.nan,) * 3, vel_ned=(math.nan,) * 3, yaw=math.nan, up=math.nan, dn=math.nan, xy=math.nan):
    sp = np.zeros(pos.SP_SIZE)
    sp[0:3] = pos_ned
    sp[3:6] = vel_ned
    sp[pos.SP_ACC:pos.SP_ACC + 3] = math.nan     # no acceleration feed-forward (as Setpoint's default)
    sp[pos.SP_YAWSPEED] = math.nan
    sp[pos.SP_YAW], sp[pos.SP_MAX_UP], sp[pos.SP_MAX_DN], sp[pos.SP_MAX_XY] = yaw, up, dn, xy
    return sp


def thrust_for(vel, vel_sp, g=None, vel_int=None):
    g = position_gains() if g is None else g
    vel_int = np.zeros(3) if vel_int is None else vel_int
    acc, thr = np.zeros(3), np.zeros(3)
    at_min = pos.velocity_control(np.asarray(vel, float), np.zeros(3), np.asarray(vel_sp, float), np.zeros(3), g,
                                  vel_int, 0.004, acc, thr)
    return acc, thr, at_min


def quat(roll, pitch, yaw):
    q = np.empty(4)
    euler_to_quat(roll, pitch, yaw, q)
    return q


def test_position_error_north_gives_a_north_velocity_and_a_nose_down_attitude():
    vel_sp = np.zeros(3)
    pos.velocity_setpoint(np.zeros(3), setpoint(pos_ned=(2.0, 0.0, 0.0)), position_gains(), vel_sp)
    assert vel_sp[0] == pytest.approx(0.95 * 2.0) and vel_sp[1] == 0.0 and vel_sp[2] == 0.0
    acc, thr, _ = thrust_for(np.zeros(3), vel_sp)
    assert acc[0] > 0.0 and thr[0] > 0.0 and thr[2] < 0.0, f"thrust {thr} should lean north and push up"
    q_sp = np.empty(4)
    att.attitude_from_thrust(thr, 0.0, q_sp)
    pitch = math.asin(2.0 * (q_sp[0] * q_sp[2] - q_sp[3] * q_sp[1]))
    assert pitch < -0.05, f"flying north at yaw 0 needs the nose down, pitch setpoint {pitch} rad"


def test_zero_error_hover_thrust_is_mpc_thr_hover():
    acc, thr, at_min = thrust_for(np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(thr, [0.0, 0.0, -0.5], atol=1e-12)
    assert not at_min


def test_velocity_limits_apply_with_the_setpoint_limits_tightening_them():
    g = position_gains()
    vel_sp = np.zeros(3)
    pos.velocity_setpoint(np.zeros(3), setpoint(pos_ned=(100.0, 100.0, -100.0)), g, vel_sp)
    assert math.hypot(vel_sp[0], vel_sp[1]) == pytest.approx(12.0) and vel_sp[2] == pytest.approx(-3.0)
    pos.velocity_setpoint(np.zeros(3), setpoint(pos_ned=(0.0, 0.0, 100.0), up=1.0, dn=0.7), g, vel_sp)
    assert vel_sp[2] == pytest.approx(0.7), "descent limited by the setpoint (landing speed)"
    pos.velocity_setpoint(np.zeros(3), setpoint(vel_ned=(0.0, 30.0, -9.0), xy=5.0, up=2.0), g, vel_sp)
    np.testing.assert_allclose(vel_sp, [0.0, 5.0, -2.0])
    pos.velocity_setpoint(np.zeros(3), setpoint(), g, vel_sp)
    np.testing.assert_array_equal(vel_sp, [0.0, 0.0, 0.0])   # nothing set: stop


def test_tilt_is_limited_to_mpc_tiltmax_air():
    _, thr, _ = thrust_for(np.zeros(3), [50.0, 0.0, 0.0])
    tilt = math.atan2(math.hypot(thr[0], thr[1]), -thr[2])
    assert tilt == pytest.approx(math.radians(45.0), abs=1e-9), f"tilt {math.degrees(tilt)} deg"


def test_thrust_limits_and_the_vertical_integrator_anti_windup():
    vel_int = np.zeros(3)
    _, thr, at_min = thrust_for(np.zeros(3), [0.0, 0.0, 10.0], vel_int=vel_int)   # fall fast
    assert at_min and thr[2] == pytest.approx(-0.12), f"collective held at MPC_THR_MIN, {thr}"
    assert vel_int[2] == 0.0, "no integration while saturated in the error's direction"
    _, thr, _ = thrust_for(np.zeros(3), [0.0, 0.0, -50.0], vel_int=vel_int)         # climb hard
    assert np.linalg.norm(thr) <= 1.0 + 1e-12 and thr[2] == pytest.approx(-1.0)


def test_attitude_from_thrust_aligns_body_z_and_heading():
    for thr, yaw in (([0.0, 0.0, -0.5], 0.7), ([0.2, -0.1, -0.5], -2.0), ([0.0, 0.3, -0.4], 3.0)):
        q = np.empty(4)
        att.attitude_from_thrust(np.array(thr), yaw, q)
        R = np.empty((3, 3))
        quat_to_dcm(q, R)
        np.testing.assert_allclose(-R[:, 2], np.array(thr) / np.linalg.norm(thr), atol=1e-12)
        heading = math.atan2(R[1, 0], R[0, 0])
        assert math.remainder(heading - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        right = [-math.sin(yaw), math.cos(yaw), 0.0]
        assert abs(np.dot(R[:, 0], right)) < 1e-12, "body x has nothing along the heading's right"


def attitude_gains(yaw_weight=0.4) -> np.ndarray:
    a = np.zeros(att.A_SIZE)
    a[att.A_ROLL_P], a[att.A_PITCH_P], a[att.A_YAW_P], a[att.A_YAW_WEIGHT] = 6.5, 6.5, 2.8, yaw_weight
    a[att.A_RATE_MAX:att.A_RATE_MAX + 3] = math.radians(220.0), math.radians(220.0), math.radians(200.0)
    return a


def test_attitude_error_signs_and_gains():
    rate = np.zeros(3)
    att.attitude_control(quat(0, 0, 0), quat(0.05, 0, 0), attitude_gains(), rate)
    assert rate[0] == pytest.approx(6.5 * 0.05, rel=1e-3) and abs(rate[1]) < 1e-9 and abs(rate[2]) < 1e-9
    att.attitude_control(quat(0, 0, 0), quat(0, -0.05, 0), attitude_gains(), rate)
    assert rate[1] == pytest.approx(-6.5 * 0.05, rel=1e-3)
    att.attitude_control(quat(0, 0, 1.0), quat(0, 0, 1.1), attitude_gains(), rate)
    # small yaw errors: the yaw weight is compensated in the gain, so MC_YAW_P holds
    assert rate[2] == pytest.approx(2.8 * 0.1, rel=0.02)


def test_attitude_rates_are_limited():
    rate = np.zeros(3)
    att.attitude_control(quat(0, 0, 0), quat(1.2, 0, 0), attitude_gains(), rate)
    assert rate[0] == pytest.approx(math.radians(220.0))


def test_tilt_is_corrected_before_yaw():
    """Reduced attitude: a large yaw error does not slow the tilt correction (the tilt part of
    the rate command stays MC_ROLL_P x the tilt angle), and the yaw part keeps its sign."""
    rate = np.zeros(3)
    att.attitude_control(quat(0, 0, 0), quat(0.2, 0, 1.5), attitude_gains(), rate)
    assert math.hypot(rate[0], rate[1]) == pytest.approx(6.5 * 0.2, rel=0.05), f"rate setpoint {rate}"
    assert 0.0 < rate[2] <= math.radians(200.0) + 1e-12
    att.attitude_control(quat(0, 0, 0), quat(0.0, 0, -0.5), attitude_gains(), rate)
    assert rate[2] == pytest.approx(-2.8 * 2 * math.sin(0.4 * 0.5 / 2) / 0.4, rel=1e-6), "yaw weighted then rescaled"


def rate_gains(p=20.0, i=20.0, d=0.4, ff=0.0, lim=30.0) -> np.ndarray:
    g = np.zeros(rc.R_SIZE)
    for axis in range(3):
        o = rc.R_STRIDE * axis
        g[o + rc.R_P], g[o + rc.R_I], g[o + rc.R_D], g[o + rc.R_FF], g[o + rc.R_INT_LIM] = p, i, d, ff, lim
    return g


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_positive_rate_error_gives_positive_torque(axis):
    rate_sp = np.zeros(3)
    rate_sp[axis] = 0.5
    alpha, torque = np.zeros(3), np.zeros(3)
    rc.rate_control(rate_sp, np.zeros(3), np.zeros(3), rate_gains(), np.zeros(3), np.zeros(3), 0.004, True, alpha)
    J = np.diag([0.03, 0.03, 0.05])
    rc.torque_from_alpha(alpha, np.zeros(3), J, torque)
    assert torque[axis] == pytest.approx(J[axis, axis] * 20.0 * 0.5, rel=0.01)
    assert all(torque[k] == 0.0 for k in range(3) if k != axis)


def test_rate_integrator_is_limited_and_stops_when_the_allocation_is_short():
    rate_int = np.zeros(3)
    alpha = np.zeros(3)
    for _ in range(2000):
        rc.rate_control(np.array([0.2, 0.0, 0.0]), np.zeros(3), np.zeros(3), rate_gains(), rate_int, np.zeros(3),
                        0.004, True, alpha)
    assert rate_int[0] == pytest.approx(30.0), f"clamped to MC_RR_INT_LIM, got {rate_int[0]}"
    rate_int[:] = 0.0
    rc.rate_control(np.array([0.2, 0.0, 0.0]), np.zeros(3), np.zeros(3), rate_gains(), rate_int,
                    np.array([0.1, 0.0, 0.0]), 0.004, True, alpha)   # 0.1 N m of roll not produced
    assert rate_int[0] == 0.0


def test_d_term_acts_on_the_measured_rate_only():
    c = np.zeros(rc.C_SIZE)
    rc.butterworth2_coefficients(0.0, 250.0, c)
    c[rc.C_D_ALPHA] = 1.0
    f = np.zeros(rc.F_SIZE)
    omega_f, deriv = np.zeros(3), np.zeros(3)
    rc.filter_rates(np.zeros(3), c, f, 0.004, omega_f, deriv)
    rc.filter_rates(np.array([0.04, 0.0, 0.0]), c, f, 0.004, omega_f, deriv)
    assert deriv[0] == pytest.approx(10.0), "d(omega)/dt of a 0.04 rad/s step over 4 ms"
    alpha = np.zeros(3)
    rc.rate_control(np.zeros(3), omega_f, deriv, rate_gains(p=0.0, i=0.0, d=0.4), np.zeros(3), np.zeros(3),
                    0.004, False, alpha)
    assert alpha[0] == pytest.approx(-4.0), "D opposes the measured angular acceleration"
    alpha_sp_step = np.zeros(3)
    rc.rate_control(np.array([1.0, 0.0, 0.0]), np.zeros(3), np.zeros(3), rate_gains(p=0.0, i=0.0, d=0.4),
                    np.zeros(3), np.zeros(3), 0.004, False, alpha_sp_step)
    assert alpha_sp_step[0] == 0.0, "a setpoint step gives no derivative kick"


def test_gyro_low_pass_has_unit_dc_gain_and_attenuates_above_cutoff():
    c = np.zeros(rc.C_SIZE)
    rc.butterworth2_coefficients(40.0, 250.0, c)
    c[rc.C_D_ALPHA] = 1.0
    f = np.zeros(rc.F_SIZE)
    omega_f, deriv = np.zeros(3), np.zeros(3)
    for _ in range(200):
        rc.filter_rates(np.array([0.3, 0.3, 0.3]), c, f, 0.004, omega_f, deriv)
    np.testing.assert_allclose(omega_f, 0.3, rtol=1e-9)
    f[:] = 0.0
    out = []
    for k in range(500):   # 100 Hz, well above the 40 Hz cutoff
        x = math.sin(2 * math.pi * 100.0 * k / 250.0)
        rc.filter_rates(np.array([x, 0.0, 0.0]), c, f, 0.004, omega_f, deriv)
        out.append(omega_f[0])
    assert max(abs(v) for v in out[100:]) < 0.35


def test_a_touchdown_shock_does_not_become_a_tilt_command():
    """One 4 ms sample of 20 m/s^2 north (a landing impact seen by the accelerometer): through
    the MPC_VELD_LP = 5 Hz low-pass (PX4's default) the D term asks for at most 0.5 m/s^2, a
    2.9 deg tilt; unfiltered it asked for 4 m/s^2 (a 22 deg tilt, seen in flight telemetry)."""
    alpha = rc.first_order_alpha(5.0, 250.0)
    peak_tilt_deg = {}
    for name, a in (("filtered", alpha), ("unfiltered", 1.0)):
        g = position_gains()
        g[pos.G_ACC_D_ALPHA] = a
        acc_f = np.zeros(3)
        worst_deg = 0.0
        for k in range(50):                               # 0.2 s at 250 Hz, the shock at k = 10
            accel_ned = np.array([20.0 if k == 10 else 0.0, 0.0, 0.0])
            pos.filter_acceleration(accel_ned, g, acc_f)
            acc, thr = np.zeros(3), np.zeros(3)
            pos.velocity_control(np.zeros(3), acc_f, np.zeros(3), np.zeros(3), g, np.zeros(3), 0.004, acc, thr)
            worst_deg = max(worst_deg, math.degrees(math.atan2(math.hypot(thr[0], thr[1]), -thr[2])))
        peak_tilt_deg[name] = worst_deg
    assert peak_tilt_deg["filtered"] < 3.5, f"peak tilt command after the shock: {peak_tilt_deg}"
    assert peak_tilt_deg["unfiltered"] > 15.0, f"the unfiltered case should show the problem: {peak_tilt_deg}"
