"""Vehicle.truth_view(): the allocation-free read of the state (views into one buffer)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import PHYSICS_DT_S, Vehicle

DT = PHYSICS_DT_S


def assert_same_truth(view, copy, where: str) -> None:
    assert view._fields == copy._fields
    for field, x, y in zip(view._fields, view, copy):
        assert np.array_equal(x, y), f"{where}: {field} view {x} != copy {y}"


@pytest.mark.parametrize("name", ["quad_x", "tri"])  # tri: a servo in the state
def test_view_equals_the_copy_on_the_ground_and_in_flight(name):
    airframe = load_airframe(name)
    vehicle = Vehicle(airframe)
    n = len(airframe.rotors)
    w_lift = np.full(n, 0.95 * airframe.rotors[0].w_max_rad_s)
    servo = np.full(len(airframe.servos), 0.1)
    seen_ground = seen_air = False
    for k in range(300):  # on the ground, then lifting off at full speed
        vehicle.step_n(4, DT, w_lift if k >= 20 else np.zeros(n), servo)
        view, copy = vehicle.truth_view(), vehicle.truth()
        assert_same_truth(view, copy, f"{name} step {k}")
        seen_ground |= view.on_ground
        seen_air |= not view.on_ground
    assert seen_ground and seen_air, f"{name}: on the ground {seen_ground}, airborne {seen_air}"
    assert vehicle.truth_view().pos_ned_m[2] < -1.0, "the vehicle should have climbed"


def test_views_are_read_only_reused_and_refreshed():
    vehicle = Vehicle(load_airframe("quad_x"))
    first = vehicle.truth_view()
    z0 = float(first.pos_ned_m[2])
    with pytest.raises(ValueError):
        first.pos_ned_m[2] = 5.0
    vehicle.reset(pos_ned_m=(0.0, 0.0, -10.0))
    vehicle.step_n(4, DT, np.zeros(4))
    second = vehicle.truth_view()
    assert not second.on_ground and first.on_ground
    for field in ("pos_ned_m", "vel_ned_m_s", "q_ned_frd", "mean_specific_force_frd_m_s2"):
        assert getattr(second, field) is getattr(first, field), f"{field}: a new array per call"
    # the first view's arrays now show the new state: who keeps values must copy them
    assert first.pos_ned_m[2] == second.pos_ned_m[2] != z0, (first.pos_ned_m, z0)
    kept = vehicle.truth()
    vehicle.step_n(4, DT, np.zeros(4))
    assert kept.pos_ned_m[2] != vehicle.truth_view().pos_ned_m[2], "truth() must be a snapshot"


def test_truth_view_allocates_nothing_and_truth_does():
    vehicle = Vehicle(load_airframe("quad_x"))
    w = np.zeros(4)
    for _ in range(10):  # compile, fill caches
        vehicle.step_n(4, DT, w)
        vehicle.truth_view()
        vehicle.truth()

    def peak_bytes(call) -> int:
        tracemalloc.start()
        try:
            for _ in range(200):
                vehicle.step_n(4, DT, w)
                call()
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    step_only = peak_bytes(lambda: None)
    view = peak_bytes(vehicle.truth_view)
    copy = peak_bytes(vehicle.truth)
    # one Truth of copies holds a 26-float buffer and 9 array objects: about 1 kB
    assert copy - step_only > 500, f"truth() peak {copy} B vs step alone {step_only} B"
    assert view - step_only < 200, f"truth_view() allocated: peak {view} B vs step alone {step_only} B"
