"""fleet/path_metrics.py: the figures' definitions on made-up tracks with known answers (no flight)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fleet.path_metrics import (MISSION_BOUNDS, PathMetricsError, SpeedProfile, corner_overshoot_m,
                                corner_speeds_m_s, cross_track_m, expected_time_s, leg_time_s, path_bound_failures,
                                path_metrics, stop_overshoot_m, turn_end_index)

START = (0.0, 0.0)
SQUARE = [START, (20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)]
L_TURN = [(0.0, 0.0), (20.0, 0.0), (20.0, 20.0)]
PROFILE = SpeedProfile(cruise_m_s=5.0, acc_m_s2=3.0, jerk_m_s3=4.0, turn_acc_m_s2=1.5)   # PX4 defaults
TURN_SPEED_M_S = math.sqrt(1.5 * 2.0 * math.tan(math.pi / 4.0))   # 90 deg, 2 m radius: sqrt(a r tan(45 deg))


def polyline_track(points, spacing_m=0.05, offset_east_m=0.0, speed_m_s=5.0):
    """(t_s, pos_ned_m) along the points at a constant speed, 10 m up."""
    pts = [np.asarray(p, float) for p in points]
    rows = []
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(2, int(np.linalg.norm(b - a) / spacing_m))
        for f in np.linspace(0.0, 1.0, n, endpoint=False):
            rows.append(a + f * (b - a))
    rows.append(pts[-1])
    ne = np.array(rows)
    ne[:, 1] += offset_east_m
    pos = np.column_stack([ne, np.full(len(ne), -10.0)])
    t = np.arange(len(ne)) * spacing_m / speed_m_s
    return t, pos


# ---------------------------------------------------------------------- the definitions
def test_cross_track_is_the_distance_to_the_legs_outside_the_corner_circles():
    on_line = np.array([[n, 0.0] for n in np.linspace(0.0, 20.0, 41)] + [[20.0, e] for e in np.linspace(0.0, 20.0, 41)])
    assert np.max(cross_track_m(on_line, L_TURN, 2.0)) < 1e-9
    cut = np.array([[19.0, 1.0], [15.0, 0.3], [20.3, 10.0]])      # the first inside the corner's circle: not counted
    assert cross_track_m(cut, L_TURN, 2.0) == pytest.approx([0.3, 0.3])


def test_carrying_on_past_a_corner_is_overshoot_until_the_vehicle_heads_along_the_next_leg():
    # carries on north 0.5 m past the circle, then turns east along n = 22.5 m (0.5 m outside the disk's far edge)
    carried_on = np.array([[n, 0.0] for n in np.linspace(18.0, 22.5, 10)] + [[22.5, e] for e in np.linspace(0.1, 5.0, 10)])
    vel = np.array([[1.0, 0.0]] * 10 + [[0.0, 1.0]] * 10)
    end = turn_end_index(carried_on, vel, L_TURN[1], L_TURN[2], 2.0)
    assert end == 10, end
    assert corner_overshoot_m(carried_on[:end + 1], *L_TURN, 2.0) == pytest.approx(0.5, abs=0.01)


def test_swinging_wide_onto_the_next_leg_is_measured_from_that_legs_line():
    # past the corner's line by 0.8 m, 3 m along the next leg (far outside the disk): 0.8 m from the inner side
    wide = np.array([[20.8, 3.0]])
    assert corner_overshoot_m(wide, *L_TURN, 2.0) == pytest.approx(0.8)


def test_turning_inside_the_disk_or_on_the_inner_side_is_no_overshoot():
    inside = np.array([[18.0, 0.0], [19.4, 0.6], [20.0, 2.0], [20.0, 5.0]])
    assert corner_overshoot_m(inside, *L_TURN, 2.0) == 0.0


def test_stop_overshoot_is_how_far_past_the_last_waypoint_along_the_last_leg():
    track = np.array([[20.0, 19.0], [20.0, 20.4], [20.1, 20.2]])
    assert stop_overshoot_m(track, L_TURN[1], L_TURN[2]) == pytest.approx(0.4)
    assert stop_overshoot_m(track[:1], L_TURN[1], L_TURN[2]) == 0.0


def test_the_corner_speed_is_the_smoothers_turn_at_most_the_cruise_speed():
    assert corner_speeds_m_s(L_TURN, 5.0, 1.5, 2.0) == pytest.approx((TURN_SPEED_M_S,))
    assert corner_speeds_m_s([(0.0, 0.0), (10.0, 0.0), (20.0, 0.0)], 5.0, 1.5, 2.0) == (5.0,)   # straight on


# ---------------------------------------------------------------------- the expected time
def test_expected_time_rest_to_rest_is_cruise_plus_the_jerk_limited_start_and_stop():
    # 20 m at 5 m/s, 3 m/s^2, 4 m/s^3: 4 s + twice (5/3 + 3/4) s x 5 / (2 x 5)
    assert expected_time_s(L_TURN[:2], 5.0, (), 3.0, 4.0) == pytest.approx(4.0 + (5.0 / 3.0 + 0.75))


def test_expected_time_of_a_square_counts_each_corners_slow_down_and_speed_up():
    change_s = (5.0 - TURN_SPEED_M_S) / 3.0 + 0.75                      # acceleration-limited change
    lost_per_corner_s = 2.0 * change_s * (5.0 - TURN_SPEED_M_S) / 10.0
    expected = 80.0 / 5.0 + (5.0 / 3.0 + 0.75) + 3 * lost_per_corner_s
    assert expected_time_s(SQUARE, 5.0, (TURN_SPEED_M_S,) * 3, 3.0, 4.0) == pytest.approx(expected)


def test_a_leg_too_short_for_the_cruise_speed_peaks_below_it():
    # jerk high enough to be no limit: the triangular profile, 2 sqrt(L / a)
    assert leg_time_s(4.0, 0.0, 0.0, 5.0, 1.0, 1e9) == pytest.approx(4.0, abs=1e-3)
    # a 10 m leg between two 1.73 m/s corners cannot reach 5 m/s (the two changes need 12.4 m)
    short = leg_time_s(10.0, TURN_SPEED_M_S, TURN_SPEED_M_S, 5.0, 3.0, 4.0)
    cruising_through = 10.0 / 5.0 + 2.0 * ((5.0 - TURN_SPEED_M_S) / 3.0 + 0.75) * (5.0 - TURN_SPEED_M_S) / 10.0
    assert 10.0 / 5.0 < cruising_through < short < 10.0 / TURN_SPEED_M_S, (short, cruising_through)


def test_corner_speeds_must_match_the_corners():
    with pytest.raises(PathMetricsError, match="3 corners"):
        expected_time_s(SQUARE, 5.0, (1.0,), 3.0, 4.0)


# ---------------------------------------------------------------------- one track's figures
def test_a_track_on_the_legs_has_no_error_and_its_length_and_time():
    t, pos = polyline_track(SQUARE)
    m = path_metrics(t, pos, SQUARE, 2.0, PROFILE)
    assert m.cross_track_max_m < 1e-6 and m.overshoot_max_m == 0.0, m
    assert m.path_length_m == pytest.approx(80.0)
    # without reports: each waypoint reached at its circle, the last 2 m before it
    assert m.flown_s == pytest.approx(78.0 / 5.0, abs=0.05), m.flown_s
    assert m.expected_s == pytest.approx(expected_time_s(SQUARE, 5.0, (TURN_SPEED_M_S,) * 3, 3.0, 4.0))


def test_reported_reached_times_set_the_flown_time_and_the_windows():
    t, pos = polyline_track(SQUARE)
    reached_s = (4.0, 8.0, 12.0, 15.9)
    m = path_metrics(t, pos, SQUARE, 2.0, PROFILE, reached_s=reached_s)
    assert m.flown_s == pytest.approx(15.9, abs=0.01) and m.reached_s == pytest.approx(reached_s, abs=0.01), m
    with pytest.raises(PathMetricsError, match="4 waypoints, but 2 reported reached"):
        path_metrics(t, pos, SQUARE, 2.0, PROFILE, reached_s=(4.0, 8.0))


def test_a_parallel_offset_shows_as_cross_track_error():
    t, pos = polyline_track([(0.0, 0.0), (20.0, 0.0)], offset_east_m=0.5)
    m = path_metrics(t, pos, L_TURN[:2], 2.0, PROFILE)
    assert m.cross_track_rms_m == pytest.approx(0.5, abs=1e-6) and m.cross_track_max_m == pytest.approx(0.5, abs=1e-6)


def test_running_wide_at_a_corner_is_overshoot_from_the_tracks_own_velocity():
    # comes in northward, runs 3 m past the corner, then heads for the next waypoint: at (23, 0) it
    # is 1 m outside the disk and 3 m outside the outgoing leg's line, and already heads along it
    t, pos = polyline_track([(0.0, 0.0), (23.0, 0.0), (20.0, 20.0)])
    m = path_metrics(t, pos, L_TURN, 2.0, PROFILE)
    assert m.corner_overshoot_m == pytest.approx((1.0,), abs=0.01), m


def test_a_waypoint_never_reached_is_an_error():
    t, pos = polyline_track([(0.0, 0.0), (10.0, 0.0)])
    with pytest.raises(PathMetricsError, match="waypoint 1"):
        path_metrics(t, pos, L_TURN[:2], 2.0, PROFILE)


# ---------------------------------------------------------------------- the bounds
def test_bound_failures_name_each_figure_with_its_numbers():
    t, pos = polyline_track(SQUARE, offset_east_m=0.6)     # north and south legs 0.6 m off: RMS ~0.42 m
    m = path_metrics(t, pos, SQUARE, 2.0, PROFILE)
    failures = path_bound_failures(m)
    assert any(f.startswith("cross-track RMS 0.") and "> 0.3 m" in f for f in failures), failures
    assert any(f.startswith("time ") and "within 25 %" in f for f in failures), failures   # 5 m/s: too fast
    on_legs = path_metrics(*polyline_track(SQUARE, speed_m_s=4.0), SQUARE, 2.0, PROFILE)
    assert path_bound_failures(on_legs) == [], (on_legs, MISSION_BOUNDS)
