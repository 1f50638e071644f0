"""The IMU's truth: mean specific force and mean body rate over one step_n call (one IMU period),
against closed forms, and through the sensor suite (HIL_SENSOR) exactly."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from sitl.airframe import AIRFRAME_DIR, airframe_from_dict, load_airframe
from sitl.dynamics import PHYSICS_DT_S, PhysicsParams, Vehicle
from sitl.environment import GRAVITY_M_S2
from sitl.geo import DEFAULT_HOME
from sitl.sensors import SensorSuite

DT = PHYSICS_DT_S  # s, physics substep
SUBSTEPS = 4  # per 250 Hz sensor period
PERIOD_S = SUBSTEPS * DT  # s
G = GRAVITY_M_S2
FREE_SPACE = PhysicsParams(ground=False, drag=False)


@pytest.fixture(scope="module")
def quad():
    return load_airframe("quad_x")


@pytest.fixture(scope="module")
def symmetric_quad():
    """quad_x with the rear arms as long as the front ones (iris has 0.20 m rear, 0.22 m front
    in y), so that two spin groups at different speeds give a pure yaw moment."""
    with (AIRFRAME_DIR / "quad_x.toml").open("rb") as handle:
        data = tomllib.load(handle)
    for rotor in data["rotors"]:
        x, y, z = rotor["position_frd_m"]
        rotor["position_frd_m"] = [x, math.copysign(0.22, y), z]
    return airframe_from_dict(data, "quad_x with symmetric arms")


def exact_sample(vehicle: Vehicle):
    suite = SensorSuite(DEFAULT_HOME, seed=0, noise=False)
    return suite.sample_hil_sensor(4000, vehicle.truth())


def test_resting_imu_reads_minus_g_and_no_rate(quad):
    vehicle = Vehicle(quad)  # body drag and rotor drag on, as in a run
    stopped = np.zeros(4)
    worst_force, worst_rate = 0.0, 0.0
    for _ in range(250):  # 1 s
        vehicle.step_n(SUBSTEPS, DT, stopped)
        truth = vehicle.truth()
        worst_force = max(worst_force, float(np.max(np.abs(
            truth.mean_specific_force_frd_m_s2 - (0.0, 0.0, -G)))))
        worst_rate = max(worst_rate, float(np.max(np.abs(truth.mean_omega_frd_rad_s))))
    assert worst_force < 1e-9, f"resting IMU mean specific force off (0, 0, -g) by {worst_force:.3e} m/s^2"
    assert worst_rate < 1e-12, f"resting IMU mean rate {worst_rate:.3e} rad/s"
    s = exact_sample(vehicle)
    assert (s.xacc, s.yacc) == pytest.approx((0.0, 0.0), abs=1e-9) and s.zacc == pytest.approx(-G, abs=1e-9), s


def test_constant_thrust_closed_form(quad):
    """Free flight, level, equal steady rotors: f = -kF sum w^2 / m along z, dv_ned/dt = g + f."""
    w = np.full(4, 900.0)  # rad/s, above hover: climbing
    vehicle = Vehicle(quad, PhysicsParams(ground=False, drag=False))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0), rotor_w_rad_s=w)
    vehicle.step_n(SUBSTEPS, DT, w)
    truth = vehicle.truth()
    f_z = -quad.rotors[0].kf_n_s2 * float(np.sum(w * w)) / quad.mass_kg  # m/s^2 FRD
    mean = truth.mean_specific_force_frd_m_s2
    assert np.allclose(mean, (0.0, 0.0, f_z), rtol=0.0, atol=1e-12), f"mean {mean} vs (0, 0, {f_z})"
    dv_expected = (G + f_z) * PERIOD_S  # m/s, NED down
    assert truth.vel_ned_m_s[2] == pytest.approx(dv_expected, abs=1e-13), (truth.vel_ned_m_s, dv_expected)
    # the IMU sees the same: delta-velocity = velocity change minus gravity's share
    assert mean[2] * PERIOD_S == pytest.approx(truth.vel_ned_m_s[2] - G * PERIOD_S, abs=1e-13)
    assert exact_sample(vehicle).zacc == pytest.approx(f_z, abs=1e-12)


def test_spin_up_mean_thrust_is_the_integral_of_the_motor_lag(quad):
    """Rotors from rest towards w_c with w(t) = w_c (1 - exp(-t/tau)): the mean of kF w^2 over
    the period, integrated in closed form, and not the thrust at the period's end."""
    w_c = 800.0  # rad/s
    tau = quad.rotors[0].tau_up_s
    vehicle = Vehicle(quad, FREE_SPACE)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0))
    vehicle.step_n(SUBSTEPS, DT, np.full(4, w_c))
    t = PERIOD_S
    integral = t - 2.0 * tau * (1.0 - math.exp(-t / tau)) + 0.5 * tau * (1.0 - math.exp(-2.0 * t / tau))
    k = 4 * quad.rotors[0].kf_n_s2 * w_c ** 2 / quad.mass_kg  # m/s^2 at full speed
    expected = -k * integral / t
    truth = vehicle.truth()
    mean_z = truth.mean_specific_force_frd_m_s2[2]
    end_z = truth.specific_force_frd_m_s2[2]
    # the RK4 stages make it Simpson's rule per 1 ms substep: error ~ (dt / tau)^4 / 180 of the
    # full-speed figure k, about 1.4e-7 k here
    assert mean_z == pytest.approx(expected, abs=5e-7 * k), \
        f"mean specific force {mean_z:.9f} vs closed form {expected:.9f} m/s^2"
    assert abs(end_z - mean_z) > 0.3 * abs(mean_z), \
        f"the end-of-period value {end_z:.4f} should differ from the mean {mean_z:.4f} (spin-up)"


def test_constant_yaw_moment_mean_rate_is_the_midpoint(symmetric_quad):
    """Spin groups at different steady speeds: constant yaw moment 2 kM (w1^2 - w2^2) about
    the principal z axis, so omega_z rises linearly and its mean is the mid-period value."""
    af = symmetric_quad
    w1, w2 = 850.0, 750.0  # rad/s: spin +1 rotors (0, 1), spin -1 rotors (2, 3)
    w = np.array([w1, w1, w2, w2])
    omega0 = 0.4  # rad/s
    vehicle = Vehicle(af, FREE_SPACE)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0), rotor_w_rad_s=w, omega_frd_rad_s=(0.0, 0.0, omega0))
    vehicle.step_n(SUBSTEPS, DT, w)
    # axis (0, 0, -1): drag torque -spin kM w^2 axis = +spin kM w^2 along z
    moment_z = 2.0 * af.rotors[0].km_nm_s2 * (w1 ** 2 - w2 ** 2)  # N m
    alpha = moment_z / af.inertia_frd_kg_m2[2, 2]  # rad/s^2
    truth = vehicle.truth()
    assert truth.omega_frd_rad_s[2] == pytest.approx(omega0 + alpha * PERIOD_S, abs=1e-12), truth.omega_frd_rad_s
    mean = truth.mean_omega_frd_rad_s
    expected = omega0 + 0.5 * alpha * PERIOD_S
    assert mean[2] == pytest.approx(expected, abs=1e-12), f"mean yaw rate {mean[2]:.12f} vs {expected:.12f}"
    assert np.allclose(mean[:2], 0.0, atol=1e-12), mean
    s = exact_sample(vehicle)
    assert s.zgyro == pytest.approx(expected, abs=1e-12), s


@pytest.mark.parametrize("height_mm", [0.5, 1.5, 2.5])  # impact in substep 1, 2 or 3 of 4
def test_ground_impact_within_the_period_shows_in_the_sample(quad, height_mm):
    """Falling at v0 onto the ground (no restitution) and at rest by the period's end: the
    accelerometer's delta-velocity is the velocity change minus gravity's, -(v0 + g T), however
    short the impact; the end-of-period specific force alone reads only the resting -g."""
    v0 = 1.0  # m/s down
    vehicle = Vehicle(quad, PhysicsParams(drag=False))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -quad.rest_height_m - height_mm * 1e-3), vel_ned_m_s=(0.0, 0.0, v0))
    vehicle.step_n(SUBSTEPS, DT, np.zeros(4))
    truth = vehicle.truth()
    assert truth.on_ground and abs(truth.vel_ned_m_s[2]) < 1e-9, \
        f"not at rest after the impact: on_ground {truth.on_ground}, v {truth.vel_ned_m_s}"
    expected_z = -(v0 + G * PERIOD_S) / PERIOD_S  # m/s^2 FRD (level): about -260
    mean = truth.mean_specific_force_frd_m_s2
    assert mean[2] == pytest.approx(expected_z, rel=1e-9), \
        f"mean specific force {mean} vs closed form {expected_z:.6f} m/s^2 (impact from {height_mm} mm)"
    assert np.allclose(mean[:2], 0.0, atol=1e-9), mean
    assert truth.specific_force_frd_m_s2[2] == pytest.approx(-G, abs=1e-6), \
        f"end-of-period specific force {truth.specific_force_frd_m_s2} (resting after the impact)"
    s = exact_sample(vehicle)
    assert s.zacc == pytest.approx(expected_z, rel=1e-9), f"HIL_SENSOR zacc {s.zacc} vs {expected_z}"


def test_means_after_reset_are_the_instantaneous_values(quad):
    vehicle = Vehicle(quad)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -5.0), omega_frd_rad_s=(0.1, -0.2, 0.3))
    truth = vehicle.truth()
    assert np.array_equal(truth.mean_omega_frd_rad_s, [0.1, -0.2, 0.3]), truth
    assert np.array_equal(truth.mean_specific_force_frd_m_s2, [0.0, 0.0, 0.0]), truth  # falling freely
    vehicle.reset()
    truth = vehicle.truth()
    assert np.allclose(truth.mean_specific_force_frd_m_s2, [0.0, 0.0, -G], atol=1e-12), truth  # on the pad
