"""Stick shaping (autopilot/navigator/stick_shaping.py) against closed forms of PX4's curves
(mathlib Functions.hpp deadzone / expo / superexpo, mc_att_control's throttle curve and tilt)."""
from __future__ import annotations

import math

import pytest

from autopilot.navigator import stick_shaping as s


def test_deadzone_is_zero_inside_and_rescaled_outside():
    assert s.deadzone(0.09, 0.1) == 0.0 and s.deadzone(-0.1, 0.1) == 0.0
    assert s.deadzone(0.55, 0.1) == pytest.approx(0.5) and s.deadzone(-1.0, 0.1) == pytest.approx(-1.0)
    assert s.deadzone(3.0, 0.1) == pytest.approx(1.0), "input clamped to [-1, 1]"


def test_expo_blends_linear_and_cubic_and_keeps_the_ends():
    assert s.expo(0.5, 0.6) == pytest.approx(0.4 * 0.5 + 0.6 * 0.125)
    assert s.expo(1.0, 0.6) == pytest.approx(1.0) and s.expo(-0.3, 0.6) == pytest.approx(-s.expo(0.3, 0.6))
    assert s.expo_deadzone(0.55, 0.6, 0.1) == pytest.approx(s.expo(0.5, 0.6))


def test_superexpo_matches_px4s_formula():
    expected = (0.31 * 0.5 + 0.69 * 0.125) * (1 - 0.7) / (1 - 0.5 * 0.7)
    assert s.superexpo(0.5, 0.69, 0.7) == pytest.approx(expected)
    assert s.superexpo(1.0, 0.69, 0.7) == pytest.approx(1.0) and s.superexpo(-1.0, 0.69, 0.7) == pytest.approx(-1.0)
    assert s.superexpo(1.0, 0.69, 1.0) == pytest.approx(1.0), "the factor is limited to 0.99"


@pytest.mark.parametrize("throttle, expected", [(-1.0, 0.08), (-0.5, 0.29), (0.0, 0.5), (0.5, 0.75), (1.0, 1.0)])
def test_throttle_curve_puts_hover_at_mid_stick(throttle, expected):
    assert s.throttle_curve(throttle, 0.08, 0.5, 1.0, linear=False) == pytest.approx(expected)


def test_linear_throttle_curve_runs_minimum_to_maximum():
    assert s.throttle_curve(0.0, 0.08, 0.3, 1.0, linear=True) == pytest.approx(0.54)
    assert s.throttle_curve(5.0, 0.08, 0.3, 1.0, linear=True) == pytest.approx(1.0)


def _euler(q):
    w, x, y, z = q
    return (math.degrees(math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))),
            math.degrees(math.asin(2 * (w * y - z * x))),
            math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def _tilt_deg(q):
    w, x, y, z = q
    return math.degrees(math.acos(1 - 2 * (x * x + y * y)))


def test_tilt_follows_the_stick_to_the_maximum():
    tilt = math.radians(35.0)
    roll, pitch, yaw = _euler(s.tilt_quaternion(1.0, 0.0, tilt, 0.3))
    assert (roll, pitch, yaw) == pytest.approx((0.0, -35.0, math.degrees(0.3))), "forward: nose down"
    roll, pitch, _ = _euler(s.tilt_quaternion(0.0, -0.5, tilt, 0.0))
    assert (roll, pitch) == pytest.approx((-17.5, 0.0)), "half left: roll left half the maximum"
    assert _tilt_deg(s.tilt_quaternion(1.0, 1.0, tilt, 0.0)) == pytest.approx(35.0), "diagonal limited to the maximum"
    assert s.tilt_quaternion(0.0, 0.0, tilt, 0.0) == pytest.approx((1.0, 0.0, 0.0, 0.0))


def test_heading_frame_rotation_and_unit_length():
    assert s.rotate_by_yaw(1.0, 0.0, math.pi / 2) == pytest.approx((0.0, 1.0))
    assert s.rotate_by_yaw(0.0, 1.0, math.pi / 2) == pytest.approx((-1.0, 0.0))
    assert s.limit_unit_length(1.0, 1.0) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))
    assert s.limit_unit_length(0.3, 0.4) == (0.3, 0.4)
