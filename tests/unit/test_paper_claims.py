"""The seed paper's T-copter claims, checked on the `tri` and `tcopter` airframes.

- Equation set 5 (`tri`): with the tail rotor tilted by the servo angle mu that cancels the net
  rotor drag moment Q_net, the body force at hover is F = [0, F3 sin mu, F1 + F2 + F3 cos mu]
  (paper's z-up), so a level hover carries a side force F3 sin mu != 0: the craft accelerates
  sideways unless it rolls.
- Equation 9 (`tcopter`): with the tail fixed (mu = 0) and a horizontal counter-thrust pair of
  spacing t whose couple t Ft equals Q_net, it holds a level hover with zero lateral and zero
  yaw acceleration.

The hover rotor speeds are found by solving the force/moment balance with scipy, from the
airframe tables, independently of the simulator's kernels; the simulator then flies them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import fsolve

from sitl.airframe import load_airframe
from sitl.dynamics import PHYSICS_DT_S, PhysicsParams, Vehicle
from sitl.environment import GRAVITY_M_S2

G = GRAVITY_M_S2
FREE_FLIGHT = PhysicsParams(ground=False, drag=False)


def tilted(axis: np.ndarray, about: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation of axis about the unit vector `about` by angle (rad)."""
    return (axis * math.cos(angle) + np.cross(about, axis) * math.sin(angle)
            + about * (about @ axis) * (1.0 - math.cos(angle)))


def body_wrench(airframe, speeds: np.ndarray, servo_angles: np.ndarray):
    """(force FRD N, moment FRD N m, drag moment of each rotor FRD N m) from the rotor table."""
    force = np.zeros(3)
    moment = np.zeros(3)
    drag_moments = []
    for rotor, w in zip(airframe.rotors, speeds):
        axis = rotor.axis_frd
        if rotor.servo is not None:
            axis = tilted(axis, airframe.servos[rotor.servo].tilt_axis_frd,
                          servo_angles[rotor.servo])
        thrust = rotor.kf_n_s2 * w ** 2 * axis
        drag = -rotor.spin * rotor.km_nm_s2 * w ** 2 * axis
        force += thrust
        moment += np.cross(rotor.position_frd_m, thrust) + drag
        drag_moments.append(drag)
    return force, moment, np.array(drag_moments)


def fly(airframe, speeds, servo_angles, duration_s):
    """Start level at -20 m with the rotors at `speeds`, hold the commands, return the truth."""
    vehicle = Vehicle(airframe, FREE_FLIGHT)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -20.0), rotor_w_rad_s=speeds, servo_angle_rad=servo_angles)
    vehicle.step_n(int(round(duration_s / PHYSICS_DT_S)), PHYSICS_DT_S, np.array(speeds),
                   np.array(servo_angles, dtype=float), np.zeros(3))
    return vehicle.truth()


def test_tri_tail_tilt_that_cancels_q_net_leaves_a_side_force():
    tri = load_airframe("tri")
    weight = tri.mass_kg * G

    def balance(x):
        w1, w2, w3, mu = x
        force, moment, _ = body_wrench(tri, np.array([w1, w2, w3]), np.array([mu]))
        return [force[2] + weight, moment[0], moment[1], moment[2]]

    w0 = math.sqrt(weight / 3.0 / tri.rotors[0].kf_n_s2)
    solution, info, ok, message = fsolve(balance, [w0, w0, w0, 0.1], full_output=True, xtol=1e-14)
    assert ok == 1, f"no hover balance for tri: {message}"
    w1, w2, w3, mu = solution
    speeds, angles = np.array([w1, w2, w3]), np.array([mu])
    force, moment, drag = body_wrench(tri, speeds, angles)
    tail = tri.rotors[2]
    f3 = tail.kf_n_s2 * w3 ** 2
    q_net = drag[:, 2].sum()  # yaw drag moment, FRD z
    # the tilt that balances the yaw moment: |x_tail| F3 sin mu = Q_net (tail z-drag cos mu)
    assert abs(abs(tail.position_frd_m[0]) * f3 * math.sin(mu) - q_net) < 1e-9 * f3, \
        f"tail moment {abs(tail.position_frd_m[0]) * f3 * math.sin(mu)} vs Q_net {q_net}"
    # equation set 5, in FRD: F = [0, F3 sin mu, -(F1 + F2 + F3 cos mu)]
    f1 = tri.rotors[0].kf_n_s2 * w1 ** 2
    f2 = tri.rotors[1].kf_n_s2 * w2 ** 2
    expected = np.array([0.0, f3 * math.sin(mu), -(f1 + f2 + f3 * math.cos(mu))])
    assert np.allclose(force, expected, atol=1e-12), f"force {force}, eq. 5 gives {expected}"
    side_force = force[1]
    assert abs(side_force) > 0.05 * f3, f"side force {side_force} N should be substantial (F3 {f3} N)"
    assert 0.05 < abs(mu) < 0.5, f"mu {mu} rad"
    # fly it: it accelerates sideways at F3 sin mu / m with no rotation and no climb
    duration_s = 1.0
    truth = fly(tri, speeds, angles, duration_s)
    a_side = side_force / tri.mass_kg
    expected_y = 0.5 * a_side * duration_s ** 2
    assert abs(truth.pos_ned_m[1] - expected_y) < 1e-6 * abs(expected_y), \
        f"tri side drift {truth.pos_ned_m[1]:.9f} m, closed form {expected_y:.9f} m (a {a_side} m/s^2)"
    assert abs(truth.pos_ned_m[2] + 20.0) < 1e-9, f"tri height changed: z {truth.pos_ned_m[2]}"
    assert np.linalg.norm(truth.omega_frd_rad_s) < 1e-9, f"tri rotates: {truth.omega_frd_rad_s}"
    assert abs(truth.specific_force_frd_m_s2[1] - a_side) < 1e-9


def test_tcopter_pair_couple_cancels_q_net_with_no_lateral_or_yaw_acceleration():
    tc = load_airframe("tcopter")
    weight = tc.mass_kg * G
    pair = [i for i, r in enumerate(tc.rotors) if abs(r.axis_frd[2]) < 1e-9]
    assert len(pair) == 2, f"tcopter pair rotors {pair}"

    def speeds_of(x):
        w1, w2, w3, wp = x
        return np.array([w1, w2, w3, wp, wp])  # the pair runs at equal speed

    def balance(x):
        force, moment, _ = body_wrench(tc, speeds_of(x), np.zeros(0))
        return [force[2] + weight, moment[0], moment[1], moment[2]]

    w0 = math.sqrt(weight / 3.0 / tc.rotors[0].kf_n_s2)
    solution, info, ok, message = fsolve(balance, [w0, w0, w0, 2000.0], full_output=True,
                                         xtol=1e-14)
    assert ok == 1, f"no hover balance for tcopter: {message}"
    speeds = speeds_of(solution)
    force, moment, drag = body_wrench(tc, speeds, np.zeros(0))
    q_net = drag[:3, 2].sum()  # yaw drag moment of the three main rotors
    t_m = abs(tc.rotors[pair[0]].position_frd_m[1] - tc.rotors[pair[1]].position_frd_m[1])
    ft = tc.rotors[pair[0]].kf_n_s2 * speeds[pair[0]] ** 2
    # equation 9: t Ft = Q_net
    assert abs(t_m * ft - q_net) < 1e-9 * q_net, f"t Ft {t_m * ft} vs Q_net {q_net} N m"
    assert q_net > 0.05, f"Q_net {q_net} N m should be substantial"
    assert abs(force[0]) < 1e-12 and abs(force[1]) < 1e-12, f"lateral force {force[:2]}"
    # fly it: no lateral drift, no yaw, no climb
    duration_s = 2.0
    truth = fly(tc, speeds, np.zeros(0), duration_s)
    lateral = float(np.linalg.norm(truth.pos_ned_m[:2]))
    q = truth.q_ned_frd
    yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
    assert lateral < 1e-9, f"tcopter drifted {lateral:.3e} m in {duration_s} s"
    assert abs(yaw) < 1e-9, f"tcopter yawed {yaw:.3e} rad in {duration_s} s"
    assert abs(truth.pos_ned_m[2] + 20.0) < 1e-9, f"tcopter height changed: z {truth.pos_ned_m[2]}"
    assert np.linalg.norm(truth.specific_force_frd_m_s2[:2]) < 1e-9, \
        f"lateral specific force {truth.specific_force_frd_m_s2}"
