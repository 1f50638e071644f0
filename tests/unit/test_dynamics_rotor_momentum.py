"""The rotors' angular momentum change in the body's Euler equation (sitl.dynamics).

    d/dt (I omega + h) + omega x (I omega + h) = M,   h = sum_r spin_r J_r w_r axis_r

so torque-free, the total angular momentum R (I omega + h) (NED, N m s) stays put while the
rotors speed up, slow down or tilt: the "inertial counter moment" of "Structural Design and
Non-linear Modeling of a Highly Stable Multi-Rotor Hovercraft" (section 2.2.5).

The reaction is PhysicsParams(rotor_reaction=True), off by default (docs/airframes.md).

Torque-free here: gravity 0 (it acts at the centre of mass anyway), ground off, body and
in-plane rotor drag off (PhysicsParams), and every rotor's kF and kM set to 0 through
set_rotor_faults(thrust_scale=0): no thrust and no drag torque, while the motor lag still moves
the rotor speeds towards their commands and the servos still slew.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import PHYSICS_DT_S, PhysicsParams, Vehicle
from sitl.dynamics.rigid_body import rotation_from_quat

DT = PHYSICS_DT_S
TORQUE_FREE = PhysicsParams(gravity_m_s2=0.0, ground=False, drag=False, rotor_reaction=True)
CONSERVATION_TOLERANCE = 1e-9  # relative to |L| at the start (norm of the NED vector change)
# kg m^2, about the spin axis: the 10-inch propeller and motor bell figure the reaction is meant to
# be flown with (docs/airframes.md "Rotor inertia"); the packaged files still carry Gazebo's 2.74e-4
PHYSICAL_ROTOR_INERTIA_KG_M2 = 4.85e-5


def with_physical_rotors(airframe):
    """The airframe with its 10-inch rotors' inertia made physical (the tcopter's small pair kept)."""
    rotors = tuple(dataclasses.replace(r, inertia_kg_m2=PHYSICAL_ROTOR_INERTIA_KG_M2)
                   if r.inertia_kg_m2 > 1e-4 else r for r in airframe.rotors)
    return dataclasses.replace(airframe, rotors=rotors)


def torque_free_vehicle(airframe, params=TORQUE_FREE) -> Vehicle:
    vehicle = Vehicle(airframe, params)
    n = len(airframe.rotors)
    vehicle.set_rotor_faults(np.zeros(n), np.zeros(n, dtype=bool))  # kF = kM = 0
    return vehicle


def rotor_axis_frd(airframe, rotor, servo_angle_rad) -> np.ndarray:
    """The rotor's axis at its servo's angle (Rodrigues about the tilt axis), FRD unit vector."""
    axis = np.asarray(rotor.axis_frd, dtype=float)
    if rotor.servo is None:
        return axis
    k = np.asarray(airframe.servos[rotor.servo].tilt_axis_frd, dtype=float)
    angle = servo_angle_rad[rotor.servo]
    return (axis * math.cos(angle) + np.cross(k, axis) * math.sin(angle)
            + k * (k @ axis) * (1.0 - math.cos(angle)))


def total_angular_momentum_ned(vehicle: Vehicle) -> np.ndarray:
    """R (I omega + sum spin J w axis): body and rotors about the centre of mass, NED, N m s."""
    airframe = vehicle.airframe
    truth = vehicle.truth()
    h_frd = np.zeros(3)
    for rotor, w in zip(airframe.rotors, truth.rotor_w_rad_s):
        h_frd += rotor.spin * rotor.inertia_kg_m2 * w * rotor_axis_frd(airframe, rotor,
                                                                        truth.servo_angle_rad)
    rot = np.zeros((3, 3))
    rotation_from_quat(*truth.q_ned_frd, rot)
    return rot @ (airframe.inertia_frd_kg_m2 @ truth.omega_frd_rad_s + h_frd)


# rotor speed commands (rad/s) held 150 ms each: spin-ups from rest, slow-downs, reversals of
# which hand leads; servo commands (rad) for the airframes that have servos
QUAD_COMMANDS = ([800.0, 300.0, 600.0, 0.0], [0.0, 900.0, 100.0, 700.0],
                 [1000.0, 1000.0, 0.0, 0.0], [200.0, 50.0, 950.0, 400.0])
TRI_COMMANDS = ([700.0, 300.0, 900.0], [100.0, 800.0, 0.0], [600.0, 600.0, 1000.0],
                [0.0, 200.0, 400.0])
TRI_SERVO_COMMANDS = (0.4, -0.4, 0.1, -0.25)  # rad, clamped to the servo's travel


@pytest.mark.parametrize("name, commands, servo_commands",
                         [("quad_x", QUAD_COMMANDS, None),
                          ("tri", TRI_COMMANDS, TRI_SERVO_COMMANDS)],
                         ids=["quad_x", "tri_tilting_tail"])
def test_total_angular_momentum_is_conserved_while_rotor_speeds_change(name, commands,
                                                                       servo_commands):
    airframe = with_physical_rotors(load_airframe(name))
    vehicle = torque_free_vehicle(airframe)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0), omega_frd_rad_s=(0.6, -0.4, 0.3))  # tumbling
    momentum0 = total_angular_momentum_ned(vehicle)
    worst = 0.0
    rotor_momentum_range = 0.0  # largest |h| reached, N m s: what the body had to absorb
    for k in range(24):  # 3.6 s
        w_cmd = np.array(commands[k % len(commands)])
        servo_cmd = None if servo_commands is None else \
            np.array([servo_commands[k % len(servo_commands)]])
        for _ in range(15):  # 10 ms between checks
            vehicle.step_n(10, DT, w_cmd, servo_cmd)
            worst = max(worst, float(np.linalg.norm(total_angular_momentum_ned(vehicle)
                                                    - momentum0)))
            truth = vehicle.truth()
            h = sum(r.inertia_kg_m2 * w for r, w in zip(airframe.rotors, truth.rotor_w_rad_s))
            rotor_momentum_range = max(rotor_momentum_range, h)
    relative = worst / float(np.linalg.norm(momentum0))
    print(f"{name}: |L0| {np.linalg.norm(momentum0):.6e} N m s, rotor momenta up to "
          f"{rotor_momentum_range:.3e} N m s, largest change of L {worst:.3e} N m s "
          f"({relative:.3e} relative)")
    assert rotor_momentum_range > 0.5 * float(np.linalg.norm(momentum0)), \
        f"rotor momenta up to {rotor_momentum_range:.3e} N m s, too small against " \
        f"|L0| {np.linalg.norm(momentum0):.3e} to test the transfer"
    assert relative < CONSERVATION_TOLERANCE, \
        f"{name}: total angular momentum moved by {worst:.3e} N m s, {relative:.3e} of " \
        f"|L0| = {np.linalg.norm(momentum0):.6e} N m s"


def test_spin_up_from_rest_counter_rotates_the_body_by_the_closed_form():
    """One rotor 0 -> 800 rad/s, body at rest: I omega = -h, so omega_z = spin J w / Izz
    (axis -z FRD) at every instant of the spin-up, and 0.703 rad/s once it is done (quad_x)."""
    quad = with_physical_rotors(load_airframe("quad_x"))
    rotor = quad.rotors[0]
    izz = quad.inertia_frd_kg_m2[2, 2]
    vehicle = torque_free_vehicle(quad)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0))
    w_cmd = np.array([800.0, 0.0, 0.0, 0.0])
    for steps in (5, 15, 480):  # mid spin-up (5 and 20 ms: tau_up 12.5 ms), then done (0.5 s)
        vehicle.step_n(steps, DT, w_cmd)
        truth = vehicle.truth()
        w = truth.rotor_w_rad_s[0]
        expected = rotor.spin * rotor.inertia_kg_m2 * w / izz  # rad/s about +z FRD
        yaw_rate = truth.omega_frd_rad_s[2]
        assert abs(yaw_rate - expected) < 1e-12 + 1e-9 * abs(expected), \
            f"yaw rate {yaw_rate:.12f} rad/s at rotor {w:.6f} rad/s, closed form {expected:.12f}"
        assert np.all(np.abs(truth.omega_frd_rad_s[:2]) < 1e-12), truth.omega_frd_rad_s
    final = rotor.spin * rotor.inertia_kg_m2 * 800.0 / izz
    print(f"quad_x: rotor 0 spun up 0 -> {w:.9f} rad/s, J_r {rotor.inertia_kg_m2:.3e} kg m^2, "
          f"body yaw rate {yaw_rate:.9f} rad/s (closed form at 800 rad/s: {final:.9f} rad/s)")
    assert abs(w - 800.0) < 1e-9 and abs(yaw_rate - final) < 1e-9 * final, (w, yaw_rate, final)


def test_gyroscopic_switch_off_leaves_the_body_unmoved_by_a_spin_up():
    """PhysicsParams(gyroscopic=False) drops h altogether: its gyroscopic torque and its
    reaction to speed changes (docs/airframes.md)."""
    quad = load_airframe("quad_x")
    params = PhysicsParams(gravity_m_s2=0.0, ground=False, drag=False, gyroscopic=False)
    vehicle = torque_free_vehicle(quad, params)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0))
    vehicle.step_n(500, DT, np.array([800.0, 0.0, 0.0, 0.0]))
    omega = vehicle.truth().omega_frd_rad_s
    assert np.all(omega == 0.0), f"body rates {omega} with the rotor momentum switched off"



def test_the_reaction_is_off_by_default():
    """PhysicsParams() keeps the gyroscopic torque but not the -dh/dt reaction: a spin-up from rest
    leaves a torque-free body unmoved (the default until the flight stack copes with it)."""
    quad = load_airframe("quad_x")
    params = PhysicsParams(gravity_m_s2=0.0, ground=False, drag=False)
    assert params.gyroscopic and not params.rotor_reaction
    vehicle = torque_free_vehicle(quad, params)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0))
    vehicle.step_n(500, DT, np.array([800.0, 0.0, 0.0, 0.0]))
    omega = vehicle.truth().omega_frd_rad_s
    assert np.all(omega == 0.0), f"body rates {omega} with the reaction off"
