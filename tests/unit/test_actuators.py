"""HIL_ACTUATOR_CONTROLS -> rotor and servo commands (sitl.actuators)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.actuators import ActuatorMap
from sitl.airframe import load_airframe


@pytest.fixture(scope="module")
def quad_map():
    return ActuatorMap(load_airframe("quad_x"))


@pytest.fixture(scope="module")
def tri_map():
    return ActuatorMap(load_airframe("tri"))


def test_motor_channels_map_linearly_to_w_max(quad_map):
    w, s = quad_map.new_outputs()
    controls = np.zeros(16)
    controls[:4] = [0.0, 0.25, 0.5, 1.0]
    invalid = quad_map.apply(controls, True, w, s)
    assert invalid == 0
    assert np.allclose(w, [0.0, 275.0, 550.0, 1100.0]), f"w_cmd {w}"


def test_invalid_motor_values_are_counted_and_sanitised(quad_map):
    w, s = quad_map.new_outputs()
    controls = np.zeros(16)
    controls[:4] = [math.nan, -0.2, 1.7, math.inf]
    controls[10] = math.nan  # an unmapped channel is ignored
    invalid = quad_map.apply(controls, True, w, s)
    assert invalid == 4, f"counted {invalid} invalid values"
    assert np.allclose(w, [0.0, 0.0, 1100.0, 0.0]), f"w_cmd {w}"


def test_disarmed_stops_motors_but_servos_follow(tri_map):
    w, s = tri_map.new_outputs()
    controls = [0.8, 0.8, 0.8, 0.5] + [0.0] * 12  # a list works too
    invalid = tri_map.apply(controls, False, w, s)
    servo = load_airframe("tri").servos[0]
    expected = servo.min_rad + 0.75 * (servo.max_rad - servo.min_rad)
    assert invalid == 0
    assert np.all(w == 0.0), f"disarmed w_cmd {w}"
    assert abs(s[0] - expected) < 1e-12, f"servo {s[0]} rad, expected {expected}"


def test_servo_range_and_invalid_values(tri_map):
    servo = load_airframe("tri").servos[0]
    w, s = tri_map.new_outputs()
    for u, expected, bad in ((-1.0, servo.min_rad, 0), (1.0, servo.max_rad, 0),
                             (0.0, 0.5 * (servo.min_rad + servo.max_rad), 0),
                             (3.0, servo.max_rad, 1), (math.nan, 0.5 * (servo.min_rad + servo.max_rad), 1)):
        controls = np.zeros(16)
        controls[3] = u
        invalid = tri_map.apply(controls, True, w, s)
        assert invalid == bad and abs(s[0] - expected) < 1e-12, \
            f"u {u}: servo {s[0]} (expected {expected}), invalid {invalid} (expected {bad})"


def test_bad_shapes_raise(quad_map):
    w, s = quad_map.new_outputs()
    with pytest.raises(ValueError):
        quad_map.apply(np.zeros(8), True, w, s)
    with pytest.raises(ValueError):
        quad_map.apply([0.0] * 15, True, w, s)
    with pytest.raises(ValueError):
        quad_map.apply(np.zeros(16), True, np.zeros(3), s)
    with pytest.raises(ValueError):
        quad_map.apply(["x"] * 16, True, w, s)
