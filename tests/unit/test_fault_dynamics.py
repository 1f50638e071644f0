"""Rotor faults in the dynamics (Vehicle.set_rotor_faults): a stopped motor gives no thrust, a
damaged propeller its remaining fraction of thrust and drag torque at the same command, judged
on the vehicle's own specific force and body rates against kF w^2 and kM w^2."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import PHYSICS_DT_S, PhysicsParams, Vehicle, VehicleError

DT = PHYSICS_DT_S
FREE = PhysicsParams(ground=False, gravity_m_s2=0.0, drag=False, gyroscopic=False)
W_RAD_S = 800.0          # rad/s, about the quad_x hover speed (802.7)
HEALTHY = np.ones(4)
RUNNING = np.zeros(4, dtype=bool)


@pytest.fixture(scope="module")
def quad():
    return load_airframe("quad_x")


def free_vehicle(quad, rotor_w_rad_s) -> Vehicle:
    vehicle = Vehicle(quad, FREE)
    vehicle.reset(pos_ned_m=(0.0, 0.0, -100.0), rotor_w_rad_s=rotor_w_rad_s)
    return vehicle


def single_rotor(index: int, w_rad_s: float) -> np.ndarray:
    w = np.zeros(4)
    w[index] = w_rad_s
    return w


def test_a_stopped_motor_gives_no_thrust_after_its_spin_down(quad):
    rotor = quad.rotors[2]
    vehicle = free_vehicle(quad, np.full(4, W_RAD_S))
    stopped = np.array([False, False, True, False])
    vehicle.set_rotor_faults(HEALTHY, stopped)
    cmd = np.full(4, W_RAD_S)
    for _ in range(500):                          # 0.5 s = 20 tau_down
        vehicle.step(DT, cmd)
    truth = vehicle.truth()
    w_left = float(truth.rotor_w_rad_s[2])
    expected_w = W_RAD_S * math.exp(-0.5 / rotor.tau_down_s)
    assert abs(w_left - expected_w) < 1e-6, \
        f"stopped rotor at {w_left:.3e} rad/s, spin-down at tau_down gives {expected_w:.3e}"
    thrust_n = -float(truth.specific_force_frd_m_s2[2]) * quad.mass_kg
    others_n = sum(r.kf_n_s2 * W_RAD_S ** 2 for i, r in enumerate(quad.rotors) if i != 2)
    own_n = rotor.kf_n_s2 * w_left ** 2
    print(f"stopped motor 2: rotor {w_left:.2e} rad/s, its thrust {own_n:.2e} N; total "
          f"{thrust_n:.6f} N vs the other three {others_n:.6f} N")
    assert own_n < 1e-9, f"stopped rotor still gives {own_n:.3e} N"
    assert abs(thrust_n - others_n) < 1e-9, f"total thrust {thrust_n} N, other rotors {others_n} N"


def test_a_stopped_motor_stays_still_whatever_the_command_and_restarts_when_cleared(quad):
    rotor = quad.rotors[1]
    vehicle = free_vehicle(quad, np.zeros(4))
    vehicle.set_rotor_faults(HEALTHY, np.array([False, True, False, False]))
    full = np.full(4, rotor.w_max_rad_s)
    for _ in range(200):
        vehicle.step(DT, full)
    w = vehicle.truth().rotor_w_rad_s
    assert w[1] == 0.0 and w[0] > 0.99 * rotor.w_max_rad_s, f"rotor speeds {w.tolist()} rad/s"
    assert vehicle.rotor_stopped.tolist() == [False, True, False, False]
    vehicle.set_rotor_faults(HEALTHY, RUNNING)
    for k in range(1, 51):
        vehicle.step(DT, full)
        expected = rotor.w_max_rad_s * (1.0 - math.exp(-k * DT / rotor.tau_up_s))
        got = float(vehicle.truth().rotor_w_rad_s[1])
        assert abs(got - expected) < 1e-9, f"restart at step {k}: {got} rad/s, lag gives {expected}"


def rotor_wrench(quad, scale: np.ndarray) -> tuple[float, float]:
    """(thrust N, yaw rate after one step rad/s) of rotor 0 alone at W_RAD_S, held at it."""
    vehicle = free_vehicle(quad, single_rotor(0, W_RAD_S))
    vehicle.set_rotor_faults(scale, RUNNING)
    vehicle.step(DT, single_rotor(0, W_RAD_S))
    truth = vehicle.truth()
    return -float(truth.specific_force_frd_m_s2[2]) * quad.mass_kg, float(truth.omega_frd_rad_s[2])


def test_thirty_percent_prop_loss_leaves_seven_tenths_of_thrust_and_torque(quad):
    rotor = quad.rotors[0]
    healthy_n, healthy_yaw = rotor_wrench(quad, HEALTHY)
    damaged_n, damaged_yaw = rotor_wrench(quad, np.array([0.7, 1.0, 1.0, 1.0]))
    closed_n = rotor.kf_n_s2 * W_RAD_S ** 2
    # yaw: the drag torque spin kM w^2 about body z (axis -z) over Izz, for one step
    closed_yaw = rotor.spin * rotor.km_nm_s2 * W_RAD_S ** 2 / quad.inertia_frd_kg_m2[2][2] * DT
    print(f"rotor 0 at {W_RAD_S} rad/s: thrust healthy {healthy_n:.6f} N (kF w^2 {closed_n:.6f}), "
          f"30 % lost {damaged_n:.6f} N, ratio {damaged_n / healthy_n:.9f}; yaw rate after 1 ms "
          f"{healthy_yaw:.6e} (closed form {closed_yaw:.6e}) -> {damaged_yaw:.6e} rad/s, ratio "
          f"{damaged_yaw / healthy_yaw:.9f}")
    assert abs(healthy_n - closed_n) < 1e-9, f"healthy thrust {healthy_n} N, kF w^2 {closed_n} N"
    assert abs(damaged_n / healthy_n - 0.7) < 1e-12, f"thrust ratio {damaged_n / healthy_n}"
    assert abs(healthy_yaw - closed_yaw) < 1e-6 * abs(closed_yaw), f"yaw {healthy_yaw} vs {closed_yaw}"
    assert abs(damaged_yaw / healthy_yaw - 0.7) < 1e-9, f"torque ratio {damaged_yaw / healthy_yaw}"


def test_rotor_faults_survive_reset_and_are_read_back(quad):
    vehicle = Vehicle(quad)
    vehicle.set_rotor_faults([1.0, 0.5, 1.0, 0.25], [True, False, False, False])
    vehicle.reset()
    assert vehicle.rotor_thrust_scale.tolist() == [1.0, 0.5, 1.0, 0.25]
    assert vehicle.rotor_stopped.tolist() == [True, False, False, False]
    vehicle.reset(rotor_w_rad_s=(100.0, 100.0, 100.0, 100.0))   # the healthy w_max bounds it
    w = vehicle.truth().rotor_w_rad_s.tolist()
    assert w == [100.0] * 4, f"reset to 100 rad/s each, the state holds {w} (stopped rotor 0)"


@pytest.mark.parametrize("scale, stopped, message", [
    ([1.0, 1.0, 1.0], RUNNING, "thrust_scale must be 4 finite numbers"),      # one value short
    ([1.0, 1.0, 1.0, float("nan")], RUNNING, "thrust_scale must be 4 finite numbers"),
    ([1.0, 1.0, 1.0, 1.5], RUNNING, "thrust_scale must lie in [0, 1]"),
    ([1.0, 1.0, 1.0, -0.1], RUNNING, "thrust_scale must lie in [0, 1]"),
    ("abcd", RUNNING, "thrust_scale must be 4 finite numbers, got 'abcd'"),
    (None, RUNNING, "thrust_scale must be 4 finite numbers, got None"),
    ([[1.0], [1.0, 1.0], 1.0, 1.0], RUNNING, "thrust_scale must be 4 finite numbers"),
    (HEALTHY, [False, True], "stopped must be 4 booleans"),
    (HEALTHY, "abcd", "stopped must be 4 booleans, got 'abcd'"),
    (HEALTHY, ["a", "b", "", "d"], "stopped must be 4 booleans"),
    (HEALTHY, [1, 0, 0, 0], "stopped must be 4 booleans"),
    (HEALTHY, [None] * 4, "stopped must be 4 booleans"),
    (HEALTHY, [[True], [True, False], True, True], "stopped must be 4 booleans"),
])
def test_bad_rotor_faults_raise_and_change_nothing(quad, scale, stopped, message):
    vehicle = Vehicle(quad)
    vehicle.set_rotor_faults([1.0, 0.5, 1.0, 1.0], [False, False, True, False])
    with pytest.raises(VehicleError) as caught:
        vehicle.set_rotor_faults(scale, stopped)
    assert str(caught.value).startswith(message), f"{scale!r}, {stopped!r}: {caught.value}"
    assert vehicle.rotor_thrust_scale.tolist() == [1.0, 0.5, 1.0, 1.0]
    assert vehicle.rotor_stopped.tolist() == [False, False, True, False]


def step_peak_bytes(vehicle: Vehicle) -> int:
    """Peak bytes traced over 200 step_n calls (after 10 that compile and fill caches)."""
    w = np.full(4, W_RAD_S)
    for _ in range(10):
        vehicle.step_n(4, DT, w)
    tracemalloc.start()
    try:
        for _ in range(200):
            vehicle.step_n(4, DT, w)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_step_with_rotor_faults_allocates_no_more_than_a_healthy_one(quad):
    healthy_b = step_peak_bytes(Vehicle(quad))
    faulted = Vehicle(quad)
    faulted.set_rotor_faults([1.0, 0.7, 1.0, 1.0], [False, False, True, False])
    faulted_b = step_peak_bytes(faulted)
    assert faulted_b - healthy_b < 100, \
        f"200 faulted steps: peak {faulted_b} B traced, healthy ones {healthy_b} B"
