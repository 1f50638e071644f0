"""Rigid-body dynamics against closed forms (sitl.dynamics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import PHYSICS_DT_S, PhysicsParams, Vehicle, VehicleError
from sitl.environment import GRAVITY_M_S2

DT = PHYSICS_DT_S
G = GRAVITY_M_S2


@pytest.fixture(scope="module")
def quad():
    return load_airframe("quad_x")


def hover_speed(airframe) -> float:
    """Equal rotor speed whose summed thrust is m g (all rotors vertical, same kF)."""
    kf_total = sum(r.kf_n_s2 for r in airframe.rotors)
    return math.sqrt(airframe.mass_kg * G / kf_total)


def test_hover_equilibrium_holds_position(quad):
    w = np.full(4, hover_speed(quad))
    vehicle = Vehicle(quad)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -10.0), rotor_w_rad_s=w)
    vehicle.step_n(10_000, DT, w)  # 10 s
    truth = vehicle.truth()
    drift = float(np.linalg.norm(truth.pos_ned_m - np.array([0.0, 0.0, -10.0])))
    assert drift < 1e-6, f"hover drift {drift:.3e} m after 10 s, pos {truth.pos_ned_m}"
    assert not truth.on_ground
    assert np.allclose(truth.specific_force_frd_m_s2, [0.0, 0.0, -G], atol=1e-9), \
        f"hover specific force {truth.specific_force_frd_m_s2}"


def test_free_fall_then_rest_on_ground(quad):
    vehicle = Vehicle(quad, PhysicsParams(drag=False))
    z0 = -10.0
    vehicle.reset(pos_ned_m=(0.0, 0.0, z0))
    w = np.zeros(4)
    rest_z = -quad.rest_height_m
    contact_time = math.sqrt(2.0 * (rest_z - z0) / G)
    worst_fall_error = 0.0
    lowest = -math.inf
    for k in range(1, 4001):
        vehicle.step(DT, w)
        t = k * DT
        z = vehicle.truth().pos_ned_m[2]
        lowest = max(lowest, vehicle.lowest_point_z_m())
        if t < contact_time - 0.03:  # well before the speculative contact margin
            worst_fall_error = max(worst_fall_error, abs(z - (z0 + 0.5 * G * t * t)))
    truth = vehicle.truth()
    assert worst_fall_error < 1e-9, f"free fall differs from z0 + g t^2/2 by {worst_fall_error:.3e} m"
    assert lowest <= 1e-12, f"a contact point went {lowest:.3e} m below the ground"
    assert abs(truth.pos_ned_m[2] - rest_z) < 1e-9, f"rests at z {truth.pos_ned_m[2]}, expected {rest_z}"
    assert np.linalg.norm(truth.vel_ned_m_s) < 1e-9, f"still moving {truth.vel_ned_m_s}"
    assert truth.on_ground
    assert np.allclose(truth.specific_force_frd_m_s2, [0.0, 0.0, -G], atol=1e-5), \
        f"specific force at rest {truth.specific_force_frd_m_s2}, expected (0, 0, -{G})"


def test_constant_thrust_climb_matches_closed_form(quad):
    params = PhysicsParams(drag=False, ground=False)
    w_value = 1.1 * hover_speed(quad)
    w = np.full(4, w_value)
    vehicle = Vehicle(quad, params)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -5.0), rotor_w_rad_s=w)
    duration_s = 3.0
    vehicle.step_n(int(round(duration_s / DT)), DT, w)
    accel_up = 4 * quad.rotors[0].kf_n_s2 * w_value ** 2 / quad.mass_kg - G
    expected_z = -5.0 - 0.5 * accel_up * duration_s ** 2
    truth = vehicle.truth()
    assert abs(truth.pos_ned_m[2] - expected_z) < 1e-9, \
        f"climb z {truth.pos_ned_m[2]:.12f} m, closed form {expected_z:.12f} m"
    assert abs(truth.vel_ned_m_s[2] + accel_up * duration_s) < 1e-9, \
        f"climb vz {truth.vel_ned_m_s[2]}, closed form {-accel_up * duration_s}"


@pytest.mark.parametrize("direction", ["up", "down"])
def test_motor_step_response_first_order(quad, direction):
    rotor = quad.rotors[0]
    params = PhysicsParams(ground=False, gravity_m_s2=0.0, drag=False, gyroscopic=False)
    vehicle = Vehicle(quad, params)
    start, target = (0.0, 900.0) if direction == "up" else (900.0, 100.0)
    tau = rotor.tau_up_s if direction == "up" else rotor.tau_down_s
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0), rotor_w_rad_s=np.full(4, start))
    cmd = np.full(4, target)
    worst = 0.0
    for k in range(1, 201):
        vehicle.step(DT, cmd)
        expected = target + (start - target) * math.exp(-k * DT / tau)
        worst = max(worst, float(np.max(np.abs(vehicle.truth().rotor_w_rad_s - expected))))
    assert worst < 1e-9, f"{direction} step differs from 1 - exp(-t/tau) by {worst:.3e} rad/s"


def asymmetric_free_body():
    """quad_x with a full, asymmetric inertia tensor, for the free-space tests."""
    from dataclasses import replace
    base = load_airframe("quad_x")
    inertia = np.array([[0.031, 0.004, -0.002], [0.004, 0.027, 0.003], [-0.002, 0.003, 0.056]])
    return replace(base, inertia_frd_kg_m2=inertia)


def test_torque_free_tumbling_conserves_energy_and_momentum():
    airframe = asymmetric_free_body()
    inertia = airframe.inertia_frd_kg_m2
    params = PhysicsParams(gravity_m_s2=0.0, ground=False, drag=False, gyroscopic=False)
    vehicle = Vehicle(airframe, params)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0), omega_frd_rad_s=(1.2, -0.7, 2.1))

    def invariants():
        truth = vehicle.truth()
        omega = truth.omega_frd_rad_s
        w, x, y, z = truth.q_ned_frd
        rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        return 0.5 * omega @ inertia @ omega, rot @ (inertia @ omega)

    energy0, momentum0 = invariants()
    w = np.zeros(4)
    vehicle.step_n(10_000, DT, w)  # 10 s
    energy1, momentum1 = invariants()
    energy_drift = abs(energy1 - energy0) / energy0
    momentum_drift = float(np.linalg.norm(momentum1 - momentum0) / np.linalg.norm(momentum0))
    assert energy_drift < 1e-9, f"rotational energy drift {energy_drift:.3e} over 10 s"
    assert momentum_drift < 1e-9, f"angular momentum drift {momentum_drift:.3e} over 10 s"


def rotating_trajectory_end(dt: float, in_wind: bool, duration_s: float = 1.0) -> np.ndarray:
    """Position + attitude after a thrusting, tumbling flight in free space. Without wind: no
    drag and no lag (the rotors start at their commands); in wind: body and in-plane rotor drag,
    and the rotors spin up from 80 % of their commands."""
    airframe = asymmetric_free_body()
    params = PhysicsParams(ground=False, drag=in_wind)
    vehicle = Vehicle(airframe, params)
    w = np.array([820.0, 780.0, 760.0, 835.0])
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0), omega_frd_rad_s=(1.5, -1.0, 2.0),
                  rotor_w_rad_s=0.8 * w if in_wind else w)
    wind_ned = np.array([3.0, -2.0, 0.5]) if in_wind else np.zeros(3)  # m/s
    vehicle.step_n(int(round(duration_s / dt)), dt, w, None, wind_ned)
    truth = vehicle.truth()
    return np.concatenate([truth.pos_ned_m, truth.q_ned_frd])


@pytest.mark.parametrize("in_wind, steps_s", [(False, (0.02, 0.01, 0.005)),
                                               (True, (0.01, 0.005, 0.0025))],
                         ids=["no_drag", "drag_in_wind_with_lag"])
def test_rk4_error_falls_16x_when_dt_halves(in_wind, steps_s):
    reference = rotating_trajectory_end(1e-4, in_wind)
    errors = [float(np.linalg.norm(rotating_trajectory_end(dt, in_wind) - reference))
              for dt in steps_s]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert errors[2] > 1e-12, f"errors {errors} too small to measure an order"
    for ratio in ratios:
        assert 13.0 < ratio < 19.0, f"RK4 error ratios {ratios} (errors {errors}), expected ~16"


def test_quaternion_norm_stays_one():
    airframe = asymmetric_free_body()
    vehicle = Vehicle(airframe, PhysicsParams(ground=False))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -1000.0), omega_frd_rad_s=(4.0, -3.0, 6.0))
    worst = 0.0
    for _ in range(2000):
        vehicle.step(DT, np.array([900.0, 600.0, 700.0, 1000.0]))
        worst = max(worst, abs(float(np.linalg.norm(vehicle.truth().q_ned_frd)) - 1.0))
    assert worst < 1e-15 * 10, f"|q| - 1 reached {worst:.3e}"


def test_at_rest_on_ground_does_not_slide_or_spin(quad):
    vehicle = Vehicle(quad)
    start = vehicle.truth()
    idle = np.full(4, 0.2 * quad.rotors[0].w_max_rad_s)  # spinning, far below lift-off
    vehicle.step_n(10_000, DT, idle)  # 10 s
    truth = vehicle.truth()
    slide = float(np.linalg.norm(truth.pos_ned_m - start.pos_ned_m))
    tilt_yaw = float(np.linalg.norm(truth.q_ned_frd[1:]))
    assert slide < 1e-9, f"slid {slide:.3e} m in 10 s at rest"
    assert tilt_yaw < 1e-9, f"attitude moved (|q_xyz| {tilt_yaw:.3e}) in 10 s at rest"
    assert np.linalg.norm(truth.omega_frd_rad_s) < 1e-9, f"body rates {truth.omega_frd_rad_s}"
    assert truth.on_ground
    thrust_per_mass = 4 * quad.rotors[0].kf_n_s2 * idle[0] ** 2 / quad.mass_kg
    assert np.allclose(truth.specific_force_frd_m_s2, [0.0, 0.0, -G], atol=1e-5), \
        f"specific force {truth.specific_force_frd_m_s2} (thrust/m {thrust_per_mass:.3f})"


def test_yaw_torque_below_friction_limit_does_not_spin_on_ground(quad):
    vehicle = Vehicle(quad)
    # CCW rotors faster: net drag torque of about 0.05 N m, far below mu m g r ~ 3.5 N m
    cmd = np.array([400.0, 400.0, 0.0, 0.0])

    def yaw_rad():
        q = vehicle.truth().q_ned_frd
        return math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))

    vehicle.step_n(2000, DT, cmd)  # the rotors spin up (about 10 time constants)
    yaw_after_spin_up = yaw_rad()
    vehicle.step_n(3000, DT, cmd)
    truth = vehicle.truth()
    yaw_steady = yaw_rad() - yaw_after_spin_up
    slide = float(np.linalg.norm(truth.pos_ned_m[:2]))
    assert abs(yaw_after_spin_up) < 1e-6, f"yawed {yaw_after_spin_up:.3e} rad while spinning up"
    # rad: contact.py's known O(dt^2) creep (in-plane rotor drag damping the free yaw within a
    # step) is ~8e-8 rad here; a free body would turn by 0.5 (0.05 / 0.055) 3^2 ~ 4 rad
    assert abs(yaw_steady) < 1e-6, f"yawed {yaw_steady:.3e} rad in 3 s under a steady torque"
    assert slide < 1e-6, f"slid {slide:.3e} m under the torque"
    assert abs(truth.omega_frd_rad_s[2]) < 1e-9, f"yaw rate {truth.omega_frd_rad_s[2]}"


def test_hard_landing_survives_and_comes_to_rest(quad):
    vehicle = Vehicle(quad)
    roll = math.radians(20.0)
    q = (math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -0.5), vel_ned_m_s=(3.0, -1.0, 10.0), q_ned_frd=q,
                  omega_frd_rad_s=(0.5, 1.0, 2.0))
    w = np.zeros(4)
    lowest = -math.inf
    highest_after_impact = math.inf
    for _ in range(5000):  # 5 s
        vehicle.step(DT, w)
        truth = vehicle.truth()
        assert np.all(np.isfinite(truth.pos_ned_m)) and np.all(np.isfinite(truth.q_ned_frd))
        lowest = max(lowest, vehicle.lowest_point_z_m())
        if truth.on_ground:
            highest_after_impact = min(highest_after_impact, truth.pos_ned_m[2])
    truth = vehicle.truth()
    assert lowest <= 1e-12, f"penetrated the ground by {lowest:.3e} m"
    assert highest_after_impact > -0.3, \
        f"bounced up to z {highest_after_impact:.3f} m after touching the ground"
    assert np.linalg.norm(truth.vel_ned_m_s) < 1e-3, f"still moving {truth.vel_ned_m_s} m/s"
    assert np.linalg.norm(truth.omega_frd_rad_s) < 1e-3, f"still turning {truth.omega_frd_rad_s}"
    assert truth.on_ground
    assert truth.pos_ned_m[2] < 0.0


def without_rotor_drag(airframe):
    from dataclasses import replace
    return replace(airframe, rotors=tuple(replace(r, inplane_drag_n_s2_m=0.0)
                                          for r in airframe.rotors))


def test_wind_drags_a_hovering_vehicle_to_the_wind_speed(quad):
    """Linear body drag only: horizontal speed approaches the wind as 1 - exp(-c t / m)."""
    from dataclasses import replace
    airframe = replace(without_rotor_drag(quad), drag_linear_n_s_m=np.array([0.5, 0.5, 0.0]),
                       drag_quadratic_n_s2_m2=np.zeros(3))
    w = np.full(4, hover_speed(airframe))
    vehicle = Vehicle(airframe, PhysicsParams(ground=False))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -50.0), rotor_w_rad_s=w)
    wind = np.array([2.0, 0.0, 0.0])
    duration_s = 2.0
    vehicle.step_n(int(duration_s / DT), DT, w, None, wind)
    expected = 2.0 * (1.0 - math.exp(-0.5 * duration_s / airframe.mass_kg))
    vn = vehicle.truth().vel_ned_m_s[0]
    assert abs(vn - expected) < 1e-9, f"north speed {vn:.12f}, closed form {expected:.12f}"


def test_gyroscopic_torque_matches_omega_cross_h(quad):
    """One spinning rotor and a body roll rate: domega/dt = I^-1 (-omega x h) at the start."""
    params = PhysicsParams(ground=False, gravity_m_s2=0.0, drag=False)
    vehicle = Vehicle(quad, params)
    w_rotor = 1000.0
    omega = np.array([1.0, 0.0, 0.0])
    rotor = quad.rotors[0]
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0), omega_frd_rad_s=omega,
                  rotor_w_rad_s=np.array([w_rotor, 0.0, 0.0, 0.0]))
    h = rotor.spin * rotor.inertia_kg_m2 * w_rotor * rotor.axis_frd
    thrust = rotor.kf_n_s2 * w_rotor ** 2 * rotor.axis_frd
    moment = np.cross(rotor.position_frd_m, thrust) - rotor.spin * rotor.km_nm_s2 * w_rotor ** 2 \
        * rotor.axis_frd
    inertia = quad.inertia_frd_kg_m2
    expected = np.linalg.solve(inertia, moment - np.cross(omega, inertia @ omega + h))
    dt = 1e-6
    vehicle.step(dt, np.array([w_rotor, 0.0, 0.0, 0.0]))
    measured = (vehicle.truth().omega_frd_rad_s - omega) / dt
    assert np.allclose(measured, expected, rtol=1e-4, atol=1e-6), \
        f"angular acceleration {measured}, expected {expected}"
    gyro_y = np.linalg.solve(inertia, -np.cross(omega, h))[1]
    assert abs(gyro_y) > 1.0, f"gyroscopic part {gyro_y} rad/s^2 too small to be tested"


def test_same_inputs_give_bit_identical_trajectories(quad):
    def run():
        vehicle = Vehicle(quad)
        rng = np.random.default_rng(7)
        wind = np.zeros(3)
        trace = []
        for k in range(3000):
            cmd = 600.0 + 300.0 * rng.random(4)
            wind[:] = rng.normal(size=3)
            vehicle.step(DT, cmd, None, wind)
            if k % 100 == 0:
                trace.append(np.concatenate(vehicle.truth()[:7]))
        return np.array(trace)

    first, second = run(), run()
    assert np.array_equal(first, second), "two identical runs differ"


def test_step_n_equals_repeated_steps(quad):
    """Same state bit for bit; the IMU means cover the call: step_n's is the average of the
    four single steps' means."""
    a, b = Vehicle(quad), Vehicle(quad)
    cmd = np.array([900.0, 880.0, 870.0, 910.0])
    a.step_n(4, DT, cmd)
    single_means = []
    for _ in range(4):
        b.step(DT, cmd)
        t = b.truth()
        single_means.append(np.concatenate([t.mean_specific_force_frd_m_s2, t.mean_omega_frd_rad_s]))
    ta, tb = a.truth(), b.truth()
    for field in ta._fields:
        if field.startswith("mean_"):
            continue
        x, y = getattr(ta, field), getattr(tb, field)
        assert np.array_equal(x, y), f"{field}: step_n {x} != 4 x step {y}"
    means = np.concatenate([ta.mean_specific_force_frd_m_s2, ta.mean_omega_frd_rad_s])
    average = np.mean(single_means, axis=0)
    assert np.allclose(means, average, rtol=0.0, atol=1e-13), f"step_n means {means} vs {average}"


def test_bad_inputs_raise_and_leave_state_unchanged(quad):
    vehicle = Vehicle(quad)
    before = vehicle.truth()
    bad_calls = [
        lambda: vehicle.step(DT, np.array([1.0, np.nan, 0.0, 0.0])),
        lambda: vehicle.step(DT, np.zeros(3)),
        lambda: vehicle.step(DT, np.zeros(4), np.zeros(1)),
        lambda: vehicle.step(DT, np.zeros(4), None, np.array([np.inf, 0.0, 0.0])),
        lambda: vehicle.step(-DT, np.zeros(4)),
        lambda: vehicle.step(float("nan"), np.zeros(4)),
        lambda: vehicle.step(1.0, np.zeros(4)),
        lambda: vehicle.step(DT, "fast"),
        lambda: vehicle.step_n(0, DT, np.zeros(4)),
        lambda: vehicle.reset(q_ned_frd=(1.0, 1.0, 0.0, 0.0)),
        lambda: vehicle.reset(rotor_w_rad_s=(1e6, 0.0, 0.0, 0.0)),
        lambda: vehicle.reset(pos_ned_m="north"),              # text: a VehicleError too
        lambda: vehicle.reset(omega_frd_rad_s=[[0.0], [0.0, 0.0], 0.0]),
    ]
    for call in bad_calls:
        with pytest.raises(VehicleError):
            call()
    after = vehicle.truth()
    for field, x, y in zip(before._fields, before, after):
        assert np.array_equal(x, y), f"{field} changed after rejected calls: {x} -> {y}"


def test_list_commands_are_accepted(quad):
    vehicle = Vehicle(quad)
    vehicle.step(DT, [100.0, 100.0, 100.0, 100.0], None, (0.0, 0.0, 0.0))
    assert np.allclose(vehicle.truth().rotor_w_rad_s, 100.0 * (1 - math.exp(-DT / 0.0125)))


def test_servo_slews_at_its_rate_and_stops_at_its_limit():
    tri = load_airframe("tri")
    servo = tri.servos[0]
    vehicle = Vehicle(tri, PhysicsParams(ground=False, gravity_m_s2=0.0))
    vehicle.reset(pos_ned_m=(0.0, 0.0, -10.0))
    w = np.zeros(3)
    command = np.array([2.0 * servo.max_rad])  # beyond the travel: clamped to max_rad
    steps_to_limit = servo.max_rad / (servo.rate_rad_s * DT)
    vehicle.step_n(10, DT, w, command)
    angle = vehicle.truth().servo_angle_rad[0]
    assert abs(angle - 10 * DT * servo.rate_rad_s) < 1e-12, f"servo at {angle} rad after 10 steps"
    vehicle.step_n(int(steps_to_limit) + 5, DT, w, command)
    angle = vehicle.truth().servo_angle_rad[0]
    assert angle == servo.max_rad, f"servo at {angle} rad, limit {servo.max_rad}"


def test_tilted_tail_thrust_points_along_the_rotated_axis():
    """tri tail at servo angle mu: its thrust lies along R_x(mu) [0, 0, -1] = [0, sin, -cos]."""
    tri = load_airframe("tri")
    mu = 0.3
    vehicle = Vehicle(tri, PhysicsParams(ground=False, gravity_m_s2=0.0, drag=False))
    w_tail = 700.0
    vehicle.reset(pos_ned_m=(0.0, 0.0, -10.0), rotor_w_rad_s=(0.0, 0.0, w_tail),
                  servo_angle_rad=(mu,))
    vehicle.step(DT, np.array([0.0, 0.0, w_tail]), np.array([mu]))
    thrust = tri.rotors[2].kf_n_s2 * w_tail ** 2
    expected = thrust / tri.mass_kg * np.array([0.0, math.sin(mu), -math.cos(mu)])
    measured = vehicle.truth().specific_force_frd_m_s2
    # the body turns slightly within the step (the tail thrust has a moment): compare loosely
    assert np.allclose(measured, expected, rtol=1e-3, atol=1e-4), f"{measured} vs {expected}"
