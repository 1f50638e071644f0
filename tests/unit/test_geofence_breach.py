"""PX4's breach prediction distances against closed forms, the breach check (position or the
predicted stopping point; fence, GF_MAX_HOR_DIST, GF_MAX_VER_DIST) and where a breach hold stops."""
from __future__ import annotations

import math

import pytest

from autopilot.commander.params import DefaultParams
from autopilot.geofence.braking import (
    BrakingLimits, braking_distance_m, horizontal_braking_distance_m, min_horizontal_fence_distance_m,
    vertical_braking_distance_m,
)
from autopilot.geofence.breach import (
    FENCE_TEXT, MAX_ALTITUDE_TEXT, MAX_DISTANCE_TEXT, breach_hold_point, check_breach, first_exit_distance,
)
from autopilot.geofence.fence import Fence
from autopilot.geofence.geometry import PolygonArea

PERIOD_S = 0.02                    # the commander's 50 Hz
DEFAULTS = BrakingLimits(3.0, 5.0, 4.0, 4.0, 3.0, PERIOD_S)   # PX4 MPC_ACC_HOR, _HOR_MAX, MPC_JERK_AUTO, UP, DOWN


def jerk_limited_stop_m(v0: float, a0: float, a_brake: float, jerk: float) -> float:
    """Closed form of the PX4 profile when the acceleration saturates: the acceleration falls
    at `jerk` from +a0 to -a_brake, holds, and rises back to 0 as the speed reaches 0."""
    t1 = (a0 + a_brake) / jerk
    v1 = v0 + a0 * t1 - 0.5 * jerk * t1 ** 2
    x1 = v0 * t1 + 0.5 * a0 * t1 ** 2 - jerk * t1 ** 3 / 6.0
    t3 = a_brake / jerk
    dv3 = 0.5 * a_brake * t3                    # speed lost while the braking eases off
    t2 = (v1 - dv3) / a_brake
    x2 = v1 * t2 - 0.5 * a_brake * t2 ** 2
    v2 = v1 - a_brake * t2
    x3 = v2 * t3 - 0.5 * a_brake * t3 ** 2 + jerk * t3 ** 3 / 6.0
    return x1 + x2 + x3


@pytest.mark.parametrize("speed", [2.0, 5.0, 10.0])
def test_braking_distance_matches_the_jerk_limited_closed_form(speed):
    got = braking_distance_m(speed, 5.0, 3.0, 4.0)
    want = jerk_limited_stop_m(speed, 5.0, 3.0, 4.0)
    assert got == pytest.approx(want, rel=1e-9), (speed, got, want)


def test_braking_distance_at_5_m_s_with_px4_defaults():
    # 14.667 m while the acceleration swings from +5 to -3 m/s^2, 7.956 m braking at 3 m/s^2,
    # 0.281 m easing off: 22.90 m, plus 0.1 m flown in the 20 ms until the next check
    assert horizontal_braking_distance_m(5.0, DEFAULTS) == pytest.approx(22.904 + 0.1, abs=1e-3)


def test_braking_with_unlimited_jerk_is_v2_over_2a():
    speed, accel = 5.0, 3.0
    got = braking_distance_m(speed, 0.0, accel, 1e6)
    assert got == pytest.approx(speed ** 2 / (2 * accel), rel=1e-4), got


def test_standstill_distances_and_the_minimum_fence_distance():
    assert braking_distance_m(0.0, 0.0, 3.0, 4.0) == 0.0
    # at rest but still accelerating at MPC_ACC_HOR_MAX: 5.40 m; PX4 keeps twice that from a fence
    assert min_horizontal_fence_distance_m(DEFAULTS) == pytest.approx(2 * jerk_limited_stop_m(0.0, 5.0, 3.0, 4.0))
    assert min_horizontal_fence_distance_m(DEFAULTS) == pytest.approx(10.807, abs=1e-3)


def test_vertical_braking_distance_is_signed_like_the_climb_rate():
    up, down = vertical_braking_distance_m(2.0, DEFAULTS), vertical_braking_distance_m(-2.0, DEFAULTS)
    assert up > 0.0 > down
    assert up == pytest.approx(jerk_limited_stop_m(2.0, 4.0, 3.0, 4.0) + 2.0 * PERIOD_S), "climb: braked at MPC_ACC_DOWN_MAX"
    assert -down == pytest.approx(jerk_limited_stop_m(2.0, 4.0, 4.0, 4.0) + 2.0 * PERIOD_S), "descent: at MPC_ACC_UP_MAX"
    assert vertical_braking_distance_m(0.0, DEFAULTS) == 0.0


def config(**overrides):
    from autopilot.geofence.params import GeofenceConfig
    return GeofenceConfig.from_params(DefaultParams(overrides), PERIOD_S)


# A square 80 m on a side around home: the north edge 40 m north.
SQUARE = Fence((PolygonArea(True, (-40.0, -40.0, 40.0, 40.0), (-40.0, 40.0, 40.0, -40.0)),))
HOME = (0.0, 0.0, 0.0)


def test_position_check_and_predicted_check_at_5_m_s():
    cfg = config()
    pos, vel = (20.0, 0.0, -5.0), (5.0, 0.0, 0.0)
    now = check_breach(SQUARE, cfg, HOME, pos, vel, predict=False)
    ahead = check_breach(SQUARE, cfg, HOME, pos, vel, predict=True)
    assert not now.any, now
    assert ahead.fence and ahead.reason == FENCE_TEXT, ahead
    assert ahead.test_ned_m[0] - pos[0] == pytest.approx(horizontal_braking_distance_m(5.0, cfg.braking)), ahead
    assert ahead.bearing_rad == pytest.approx(0.0)
    # 16 m short of the edge at 5 m/s the prediction (23 m) already crosses it; 24 m short it does not
    assert not check_breach(SQUARE, cfg, HOME, (16.0, 0.0, -5.0), vel, predict=True).fence


def test_predicted_point_follows_the_velocity_direction():
    cfg = config()
    b = check_breach(SQUARE, cfg, HOME, (0.0, 0.0, -5.0), (0.0, -3.0, 0.0), predict=True)
    assert b.test_ned_m[1] == pytest.approx(-horizontal_braking_distance_m(3.0, cfg.braking)) and b.test_ned_m[0] == pytest.approx(0.0)


def test_max_horizontal_and_vertical_distance_from_home():
    cfg = config(GF_MAX_HOR_DIST=30.0, GF_MAX_VER_DIST=20.0)
    still = (0.0, 0.0, 0.0)
    assert not check_breach(Fence(), cfg, HOME, (29.9, 0.0, -19.9), still, predict=False).any
    far = check_breach(Fence(), cfg, HOME, (21.3, 21.3, -5.0), still, predict=False)     # 30.12 m out
    assert far.max_distance and not far.max_altitude and far.reason == MAX_DISTANCE_TEXT, far
    high = check_breach(Fence(), cfg, HOME, (0.0, 0.0, -20.0), still, predict=False)
    assert high.max_altitude and high.reason == MAX_ALTITUDE_TEXT, high
    assert not check_breach(Fence(), config(), HOME, (1e4, 0.0, -1e3), still, predict=False).any, "0 = off"
    assert not check_breach(Fence(), cfg, None, (1e4, 0.0, -1e3), still, predict=False).any, "no home: off"


def test_climbing_toward_the_ceiling_is_predicted():
    cfg = config(GF_MAX_VER_DIST=20.0)
    b = check_breach(Fence(), cfg, HOME, (0.0, 0.0, -18.0), (0.0, 0.0, -2.0), predict=True)
    assert b.max_altitude and b.vertical_braking_m > 2.0, b


def test_fence_breach_holds_the_minimum_fence_distance_inside_the_edge():
    cfg = config()
    pos = (20.0, 5.0, -5.0)
    b = check_breach(SQUARE, cfg, HOME, pos, (5.0, 0.0, 0.0), predict=True)
    hold = breach_hold_point(b, SQUARE, cfg, HOME, pos)
    assert hold[0] == pytest.approx(40.0 - cfg.min_hor_fence_dist_m), hold
    assert hold[1:] == pytest.approx((5.0, -5.0)), hold


def test_a_vehicle_already_outside_holds_back_inside():
    cfg = config()
    pos = (40.3, 0.0, -5.0)                   # just past the edge, position check
    b = check_breach(SQUARE, cfg, HOME, pos, (4.0, 0.0, 0.0), predict=False)
    assert b.fence
    hold = breach_hold_point(b, SQUARE, cfg, HOME, pos)
    assert hold[0] == pytest.approx(40.3 - cfg.min_hor_fence_dist_m), hold
    assert SQUARE.allows(hold[0], hold[1])


def test_max_distance_hold_is_on_the_line_from_home():
    cfg = config(GF_MAX_HOR_DIST=50.0)
    pos = (30.0, 30.0, -5.0)
    b = check_breach(Fence(), cfg, HOME, pos, (3.0, 3.0, 0.0), predict=True)
    assert b.max_distance, b
    hold = breach_hold_point(b, Fence(), cfg, HOME, pos)
    assert math.hypot(hold[0], hold[1]) == pytest.approx(50.0 - cfg.min_hor_fence_dist_m), hold
    assert math.atan2(hold[1], hold[0]) == pytest.approx(math.pi / 4), hold


@pytest.mark.parametrize("height_m, predict", [(12.5, True), (20.1, False)])
def test_ceiling_hold_is_the_minimum_vertical_distance_below_the_stop_or_the_ceiling(height_m, predict):
    cfg = config(GF_MAX_VER_DIST=20.0)
    pos = (0.0, 0.0, -height_m)
    b = check_breach(Fence(), cfg, HOME, pos, (0.0, 0.0, -2.0), predict=predict)
    assert b.max_altitude, b
    hold = breach_hold_point(b, Fence(), cfg, HOME, pos)
    stop_height = min(height_m + b.vertical_braking_m, 20.0)
    assert -hold[2] == pytest.approx(stop_height - cfg.min_ver_fence_dist_m), (hold, b)
    assert -hold[2] < 20.0 - 5.0, f"PX4 MPC_ACC_* defaults: about 5.5 m below the ceiling; {hold}"


def test_first_exit_distance_through_a_hole():
    fence = Fence(SQUARE.areas + (PolygonArea(False, (10.0, 10.0, 20.0, 20.0), (-5.0, 5.0, 5.0, -5.0)),))
    assert first_exit_distance(fence, 0.0, 0.0, 1.0, 0.0, 100.0) == pytest.approx(10.0)
    assert first_exit_distance(fence, 0.0, 10.0, 1.0, 0.0, 100.0) == pytest.approx(40.0)
    assert first_exit_distance(fence, 0.0, 10.0, 1.0, 0.0, 30.0) is None
    assert first_exit_distance(fence, 15.0, 0.0, 1.0, 0.0, 30.0) == 0.0
