"""Control allocation: effectiveness from geometry, desaturation priority, motor/servo commands.

The rotor forces and torques are recomputed here from the motor commands with the simulator's
conventions (docs/architecture.md), independently of the allocation code."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.airframe import STANDARD_GRAVITY_M_S2, autopilot_airframe_from_dict, load_autopilot_airframe
from autopilot.control.allocation import Allocator

AIRFRAMES = ("quad_x", "quad_plus", "hex_x", "tri", "tcopter")


def wrench_from_commands(airframe, motor_u, servo_u):
    """Torque (N m, FRD) and force (N, FRD) of the rotors for HIL commands, from first principles:
    w = u w_max, T = kF w^2 along the (tilted) axis, drag torque -spin kM w^2 axis."""
    torque = np.zeros(3)
    force = np.zeros(3)
    for i, rotor in enumerate(airframe.rotors):
        axis = np.array(rotor.axis_frd)
        if rotor.servo is not None:
            servo = airframe.servos[rotor.servo]
            angle = servo.min_rad + 0.5 * (servo_u[rotor.servo] + 1.0) * (servo.max_rad - servo.min_rad)
            k = np.array(servo.tilt_axis_frd)
            axis = axis * math.cos(angle) + np.cross(k, axis) * math.sin(angle) + k * np.dot(k, axis) * (1 - math.cos(angle))
        w = motor_u[i] * rotor.w_max_rad_s
        thrust = rotor.kf_n_s2 * w * w * axis
        force += thrust
        torque += np.cross(rotor.position_frd_m, thrust) - rotor.spin * rotor.km_nm_s2 * w * w * axis
    return torque, force


@pytest.mark.parametrize("name", AIRFRAMES)
def test_allocation_reproduces_demanded_torque_and_thrust(name):
    airframe = load_autopilot_airframe(name)
    alloc = Allocator(airframe)
    hover_n = airframe.mass_kg * STANDARD_GRAVITY_M_S2
    for demand in ([0.0, 0.0, 0.0, hover_n], [0.05, -0.04, 0.01, hover_n], [-0.1, 0.08, -0.02, 1.2 * hover_n]):
        demand = np.array(demand)
        for _ in range(30):  # tilted rotors: the linearisation point settles over a few calls
            alloc.allocate(demand)
        assert not alloc.flags.any(), f"{name}: unexpected saturation for {demand}"
        np.testing.assert_allclose(alloc.achieved[:4], demand, atol=1e-9, err_msg=f"{name} model")
        assert np.all(np.abs(alloc.achieved[4:]) < 1e-9), f"{name}: in-plane force {alloc.achieved[4:]}"
        torque, force = wrench_from_commands(airframe, alloc.motor_u, alloc.servo_u)
        tol = 2e-3 if alloc.n_servos else 1e-9  # the servo column is a linearisation
        np.testing.assert_allclose(torque, demand[:3], atol=tol * max(1.0, hover_n),
                                   err_msg=f"{name}: torque from the commands {torque} vs {demand[:3]}")
        assert abs(-force[2] - demand[3]) < tol * hover_n, f"{name}: thrust {-force[2]} vs {demand[3]}"


def test_quad_x_roll_torque_speeds_up_the_left_motors():
    alloc = Allocator(load_autopilot_airframe("quad_x"))  # PX4 order: FR, RL, FL, RR
    alloc.allocate(np.array([0.2, 0.0, 0.0, 15.0]))
    fr, rl, fl, rr = alloc.motor_u
    assert fl > fr and rl > rr, f"positive roll (right side down) needs the left rotors faster: {alloc.motor_u}"
    alloc.allocate(np.array([0.0, 0.2, 0.0, 15.0]))
    fr, rl, fl, rr = alloc.motor_u
    assert fr > rr and fl > rl, f"positive pitch (nose up) needs the front rotors faster: {alloc.motor_u}"
    alloc.allocate(np.array([0.0, 0.0, 0.05, 15.0]))
    fr, rl, fl, rr = alloc.motor_u
    assert fr > fl and rl > rr, f"positive yaw needs the CCW rotors (FR, RL) faster: {alloc.motor_u}"


def test_motor_command_is_the_square_root_of_the_thrust_fraction():
    airframe = load_autopilot_airframe("quad_x")
    alloc = Allocator(airframe)
    hover_n = airframe.mass_kg * STANDARD_GRAVITY_M_S2
    alloc.allocate(np.array([0.0, 0.0, 0.0, hover_n]))
    rotor = airframe.rotors[0]
    expected = math.sqrt(hover_n / 4 / rotor.kf_n_s2) / rotor.w_max_rad_s   # u = sqrt(T/kF) / w_max
    np.testing.assert_allclose(alloc.motor_u, expected, rtol=1e-12)


def test_desaturation_reduces_yaw_first_and_keeps_roll_pitch():
    airframe = load_autopilot_airframe("quad_x")
    alloc = Allocator(airframe)
    hover_n = airframe.mass_kg * STANDARD_GRAVITY_M_S2
    demand = np.array([0.5, -0.3, 2.0, hover_n])   # far more yaw than the drag torques can give
    alloc.allocate(demand)
    roll_pitch_reduced, thrust_shifted, yaw_reduced = alloc.flags
    assert yaw_reduced and not roll_pitch_reduced and not thrust_shifted, f"flags {alloc.flags}"
    np.testing.assert_allclose(alloc.achieved[[0, 1, 3]], demand[[0, 1, 3]], atol=1e-9)
    assert 0.0 < alloc.achieved[2] < demand[2], f"yaw {alloc.achieved[2]} should be reduced, same sign"
    assert np.all(alloc.eta >= 0.0) and np.all(alloc.eta <= 1.0)


def test_desaturation_shifts_thrust_before_reducing_roll():
    airframe = load_autopilot_airframe("quad_x")
    alloc = Allocator(airframe)
    demand = np.array([1.5, 0.0, 0.0, 0.95 * alloc.thrust_max_n])   # near full thrust plus a large roll
    alloc.allocate(demand)
    roll_pitch_reduced, thrust_shifted, _ = alloc.flags
    assert thrust_shifted and not roll_pitch_reduced, f"flags {alloc.flags}, achieved {alloc.achieved}"
    assert alloc.achieved[0] == pytest.approx(1.5, abs=1e-9)
    assert alloc.achieved[3] < demand[3]
    demand = np.array([6.0, 3.0, 0.0, 0.5 * alloc.thrust_max_n])    # beyond the roll/pitch authority
    alloc.allocate(demand)
    assert alloc.flags[0], "roll/pitch must be reduced when no thrust shift fits"
    ratio = alloc.achieved[1] / alloc.achieved[0]
    assert ratio == pytest.approx(0.5, rel=1e-6), f"roll/pitch direction kept: {alloc.achieved}"
    assert np.all(alloc.eta >= -1e-12) and np.all(alloc.eta <= 1.0 + 1e-12)


def test_tri_trim_tilt_cancels_the_tail_drag_torque():
    airframe = load_autopilot_airframe("tri")
    alloc = Allocator(airframe)
    tail = airframe.rotors[2]
    # hover, zero torque: l F3 sin(mu) = (kM/kF) F3 cos(mu)  ->  tan(mu) = (kM/kF) / l
    expected = math.atan((tail.km_nm_s2 / tail.kf_n_s2) / -tail.position_frd_m[0])
    assert alloc.hover_tilt_rad[0] == pytest.approx(expected, abs=1e-6), \
        f"trim tilt {math.degrees(alloc.hover_tilt_rad[0]):.3f} deg, expected {math.degrees(expected):.3f}"
    # the servo is what yaws it: more yaw demand moves the tilt
    hover_n = airframe.mass_kg * STANDARD_GRAVITY_M_S2
    alloc.allocate(np.array([0.0, 0.0, 0.0, hover_n]))
    trim_u = alloc.servo_u[0]
    alloc.allocate(np.array([0.0, 0.0, 0.1, hover_n]))
    assert alloc.servo_u[0] < trim_u, "positive yaw torque needs the tail thrust turned toward -y"


def test_tcopter_pair_cancels_the_rotor_drag_and_yaws():
    airframe = load_autopilot_airframe("tcopter")
    alloc = Allocator(airframe)
    hover_n = airframe.mass_kg * STANDARD_GRAVITY_M_S2
    alloc.allocate(np.array([0.0, 0.0, 0.0, hover_n]))
    pair = alloc.eta[3:5].copy()
    assert np.all(pair > 0.1) and pair[0] == pytest.approx(pair[1], rel=1e-9), f"pair thrust fractions {pair}"
    torque, force = wrench_from_commands(airframe, alloc.motor_u, alloc.servo_u)
    assert abs(torque[2]) < 1e-9 and abs(force[0]) < 1e-9, f"net yaw {torque[2]}, net pair force {force[0]}"
    alloc.allocate(np.array([0.0, 0.0, -0.05, hover_n]))   # nose left: more pair thrust
    assert np.all(alloc.eta[3:5] > pair)


def test_channel_map_fills_the_16_controls():
    airframe = load_autopilot_airframe("tri")
    alloc = Allocator(airframe)
    out = np.full(16, 7.0)
    alloc.write_controls(out, np.array([0.1, 0.2, 0.3]), np.array([-0.5]))
    np.testing.assert_array_equal(out[:4], [0.1, 0.2, 0.3, -0.5])
    assert np.all(out[4:] == 0.0), "unused channels are 0"


def test_airframe_without_yaw_authority_is_refused():
    data = {
        "name": "flat", "description": "four rotors all spinning the same way", "mav_type": "QUADROTOR",
        "body": {"mass_kg": 1.0, "inertia_frd_kg_m2": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.02]]},
        "rotor_defaults": {"axis_frd": [0.0, 0.0, -1.0], "kf_n_s2": 5.84e-6, "km_nm_s2": 0.0, "w_max_rad_s": 1100.0,
                           "radius_m": 0.127},
        "rotors": [{"name": f"r{i}", "position_frd_m": p, "spin": 1}
                   for i, p in enumerate(([0.2, 0.2, 0], [-0.2, -0.2, 0], [0.2, -0.2, 0], [-0.2, 0.2, 0]))],
        "channels": [{"index": i, "kind": "motor", "target": i} for i in range(4)],
    }
    with pytest.raises(ValueError, match="rank deficient"):
        Allocator(autopilot_airframe_from_dict(data))


@pytest.mark.parametrize("failed", range(4))
def test_quad_x_without_one_motor_keeps_a_collective_when_the_exact_split_runs_a_rotor_below_zero(failed):
    """The Iris arms differ front (0.22 m) to back (0.20 m): with one rotor removed, the zero-torque
    split runs the opposite rotor slightly below zero (share -0.004 of the collective). That rotor
    is clipped at 0 with a small torque error instead of leaving no collective at all (it left 0
    thrust on every rotor, and the vehicle fell)."""
    af = load_autopilot_airframe("quad_x")
    alloc = Allocator(af)
    alloc.set_failed_rotors([failed])
    weight_n = af.mass_kg * STANDARD_GRAVITY_M_S2
    most_n = 2 * af.rotors[0].thrust_max_n                 # two rotors at full thrust carry it all
    for demand_n, want_n in ((0.5 * weight_n, 0.5 * weight_n), (weight_n, min(weight_n, most_n)),
                             (1.2 * weight_n, min(1.2 * weight_n, most_n))):
        alloc.allocate(np.array([0.0, 0.0, 0.0, demand_n]))
        thrust_n = alloc.achieved[3]
        assert thrust_n >= 0.97 * want_n, (failed, demand_n, thrust_n, want_n, alloc.eta)
        assert np.max(np.abs(alloc.achieved[0:2])) < 0.1, (failed, alloc.achieved, alloc.eta)
        assert abs(alloc.eta[failed]) < 1e-12, alloc.eta
