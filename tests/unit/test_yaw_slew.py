"""autopilot/navigator/yaw_slew.py: the auto tasks' yaw setpoint at MPC_YAWRAUTO_MAX."""
from __future__ import annotations

import math

import pytest

from autopilot.navigator.yaw_slew import YAW_SLEW_RAD_S, YawSlew

DT_S = 0.02      # the navigator's 50 Hz


def test_the_setpoint_moves_at_most_the_slew_rate_and_stops_on_the_target():
    slew = YawSlew()
    slew.reset(0.0)
    first = slew.update(math.radians(90.0), DT_S)
    assert first == pytest.approx(YAW_SLEW_RAD_S * DT_S)
    for _ in range(200):
        slew.update(math.radians(90.0), DT_S)
    assert slew.yaw_sp_rad == pytest.approx(math.radians(90.0)) and abs(slew.yawspeed_rad_s) < 1e-4, slew.yawspeed_rad_s


def test_the_feed_forward_is_the_low_passed_rate_of_the_setpoint():
    slew = YawSlew()
    slew.reset(0.0)
    rates = [slew.update(math.pi - 0.01, DT_S) and slew.yawspeed_rad_s for _ in range(50)]   # 1 s of a 3 s turn
    alpha = DT_S / (DT_S + 0.2)                                            # PX4's 0.2 s filter
    assert rates == pytest.approx([YAW_SLEW_RAD_S * (1.0 - (1.0 - alpha) ** k) for k in range(1, 51)])


def test_it_turns_the_short_way_across_pi():
    slew = YawSlew()
    slew.reset(math.radians(170.0))
    yaw = slew.update(math.radians(-170.0), DT_S)
    assert math.degrees(yaw) == pytest.approx(170.0 + math.degrees(YAW_SLEW_RAD_S * DT_S)), math.degrees(yaw)


def test_a_nan_target_is_uncontrolled_and_the_next_turn_starts_from_the_vehicles_yaw():
    slew = YawSlew()
    slew.reset(0.0)
    assert math.isnan(slew.update(math.nan, DT_S))
    assert slew.update(math.radians(90.0), DT_S, vehicle_yaw_rad=math.radians(45.0)) == pytest.approx(
        math.radians(45.0) + YAW_SLEW_RAD_S * DT_S)
