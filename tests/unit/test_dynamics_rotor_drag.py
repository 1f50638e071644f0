"""In-plane rotor drag (sitl.dynamics.rotor_drag) against an independent numpy formula and a
closed form: F_i = -c_i |w_i| (I - a_i a_i^T)(va + omega x r_i) at hub r_i, zero when stopped."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import PhysicsParams, Vehicle
from sitl.dynamics.air_density import air_density_ratio
from sitl.environment import GRAVITY_M_S2

G = GRAVITY_M_S2
TINY_DT_S = 1e-6  # s: one step this short reads the derivative at the initial state
# rotors' wrench and air only: no gravity, no ground, no gyroscopic torque
WRENCH_ONLY = PhysicsParams(gravity_m_s2=0.0, ground=False, drag=True, gyroscopic=False)


def rotation(q) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def tilted(axis, about, angle):
    return (axis * math.cos(angle) + np.cross(about, axis) * math.sin(angle)
            + about * (about @ axis) * (1.0 - math.cos(angle)))


def without_body_drag(airframe):
    return replace(airframe, drag_linear_n_s_m=np.zeros(3), drag_quadratic_n_s2_m2=np.zeros(3))


def expected_wrench(airframe, speeds, servo_angles, va_frd, omega_frd):
    """(thrust force, thrust + torque moment, rotor-drag force, rotor-drag moment), FRD."""
    thrust_f, thrust_m = np.zeros(3), np.zeros(3)
    drag_f, drag_m = np.zeros(3), np.zeros(3)
    for rotor, w in zip(airframe.rotors, speeds):
        axis = rotor.axis_frd
        if rotor.servo is not None:
            axis = tilted(axis, airframe.servos[rotor.servo].tilt_axis_frd,
                          servo_angles[rotor.servo])
        r = rotor.position_frd_m
        thrust = rotor.kf_n_s2 * w ** 2 * axis
        thrust_f += thrust
        thrust_m += np.cross(r, thrust) - rotor.spin * rotor.km_nm_s2 * w ** 2 * axis
        v_hub = va_frd + np.cross(omega_frd, r)
        force = -rotor.inplane_drag_n_s2_m * abs(w) * (v_hub - axis * (axis @ v_hub))
        drag_f += force
        drag_m += np.cross(r, force)
    return thrust_f, thrust_m, drag_f, drag_m


CASES = [("quad_x", None), ("hex_x", None), ("tri", 0.3)]


@pytest.mark.parametrize("name,servo_angle", CASES)
def test_rotor_drag_force_and_moment_match_the_formula(name, servo_angle):
    airframe = without_body_drag(load_airframe(name))
    speeds = np.array([500.0 + 60.0 * i for i in range(len(airframe.rotors))])  # rad/s
    servos = np.full(len(airframe.servos), servo_angle if servo_angle is not None else 0.0)
    roll, pitch, yaw = 0.2, -0.15, 0.7  # rad
    q = np.array([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
    for half, axis in ((pitch / 2, 2), (yaw / 2, 3)):  # q <- q_yaw (x) q_pitch (x) q_roll
        turn = np.zeros(4)
        turn[0], turn[axis] = math.cos(half), math.sin(half)
        w0, x0, y0, z0 = turn
        w1, x1, y1, z1 = q
        q = np.array([w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1, w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
                      w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1, w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1])
    vel_ned = np.array([1.0, -0.5, 0.3])  # m/s
    wind_ned = np.array([3.0, 2.0, -0.5])  # m/s
    omega = np.array([0.4, -0.3, 0.8])  # rad/s FRD
    vehicle = Vehicle(airframe, WRENCH_ONLY)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0), vel_ned_m_s=vel_ned, q_ned_frd=q,
                  omega_frd_rad_s=omega, rotor_w_rad_s=speeds, servo_angle_rad=servos)
    va_frd = rotation(q).T @ (vel_ned - wind_ned)
    thrust_f, thrust_m, drag_f, drag_m = expected_wrench(airframe, speeds, servos, va_frd, omega)
    vehicle.step(TINY_DT_S, speeds, servos, wind_ned)
    truth = vehicle.truth()
    drag_f_measured = truth.specific_force_frd_m_s2 * airframe.mass_kg - thrust_f
    inertia = airframe.inertia_frd_kg_m2
    alpha = (truth.omega_frd_rad_s - omega) / TINY_DT_S
    moment_measured = inertia @ alpha + np.cross(omega, inertia @ omega)
    drag_m_measured = moment_measured - thrust_m
    assert np.linalg.norm(drag_f) > 0.05 and np.linalg.norm(drag_m) > 1e-3, \
        f"{name}: rotor drag {drag_f} N, {drag_m} N m too small to test"
    assert np.allclose(drag_f_measured, drag_f, rtol=1e-4, atol=1e-6), \
        f"{name}: rotor drag force {drag_f_measured} N, formula {drag_f} N"
    assert np.allclose(drag_m_measured, drag_m, rtol=1e-3, atol=1e-5), \
        f"{name}: rotor drag moment {drag_m_measured} N m, formula {drag_m} N m"


def test_rotor_drag_is_proportional_to_rotor_speed_and_zero_when_stopped():
    """Level, no rotation, 5 m/s wind: horizontal force = -(rho/rho0 D_quad |va| + sum c w) va."""
    airframe = load_airframe("hex_x")
    wind_ned = np.array([5.0, 0.0, 0.0])  # m/s
    forces_n = []
    for w in (0.0, 300.0, 600.0):  # rad/s
        speeds = np.full(6, w)
        vehicle = Vehicle(airframe, WRENCH_ONLY)
        vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0), rotor_w_rad_s=speeds)
        vehicle.step(TINY_DT_S, speeds, None, wind_ned)
        forces_n.append(vehicle.truth().specific_force_frd_m_s2[0] * airframe.mass_kg)
    # va = -5 m/s along x: drag +x, at the ISA density 50 m above a sea-level home
    body_n = airframe.drag_quadratic_n_s2_m2[0] * 5.0 * 5.0 * air_density_ratio(50.0)
    c_total = sum(r.inplane_drag_n_s2_m for r in airframe.rotors)
    expected = [body_n + c_total * w * 5.0 for w in (0.0, 300.0, 600.0)]
    assert np.allclose(forces_n, expected, rtol=1e-6), \
        f"hex_x drag in 5 m/s at 0/300/600 rad/s: {forces_n} N, expected {expected} N"
    rotor_part = [f - forces_n[0] for f in forces_n]
    assert abs(rotor_part[2] - 2.0 * rotor_part[1]) < 1e-6 * rotor_part[2], \
        f"rotor drag not proportional to speed: {rotor_part} N"


def test_hover_in_wind_approaches_the_wind_speed_by_rotor_drag_alone():
    """quad_x with hubs in the centre-of-mass plane and no body drag, hovering in a steady
    wind: equal in-plane drags with no net moment, so v = W (1 - exp(-sum(c w) t / m))."""
    base = without_body_drag(load_airframe("quad_x"))
    rotors = tuple(replace(r, position_frd_m=np.array([*r.position_frd_m[:2], 0.0]))
                   for r in base.rotors)
    airframe = replace(base, rotors=rotors)
    w_hover = math.sqrt(airframe.mass_kg * G / sum(r.kf_n_s2 for r in rotors))
    speeds = np.full(4, w_hover)
    vehicle = Vehicle(airframe, PhysicsParams(ground=False))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0), rotor_w_rad_s=speeds)
    wind_ned = np.array([2.0, 0.0, 0.0])  # m/s
    duration_s = 3.0
    vehicle.step_n(3000, 0.001, speeds, None, wind_ned)
    k_total = sum(r.inplane_drag_n_s2_m for r in rotors) * w_hover  # N/(m/s)
    expected = 2.0 * (1.0 - math.exp(-k_total * duration_s / airframe.mass_kg))
    truth = vehicle.truth()
    assert abs(truth.vel_ned_m_s[0] - expected) < 1e-9, \
        f"north speed {truth.vel_ned_m_s[0]:.12f} m/s, closed form {expected:.12f} m/s"
    assert np.linalg.norm(truth.omega_frd_rad_s) < 1e-12, f"rotates: {truth.omega_frd_rad_s}"
    assert expected > 0.5, f"closed form {expected} m/s too small to test"
