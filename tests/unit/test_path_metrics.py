"""fleet/path_metrics.py on synthetic tracks with known answers."""
from __future__ import annotations

import numpy as np
import pytest

from fleet.path_metrics import PathMetricsError, expected_time_s, path_metrics

SQUARE = [(20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)]


def polyline_track(points, spacing_m=0.05, offset_east_m=0.0, speed_m_s=5.0):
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


def test_a_track_on_the_legs_has_no_error_and_its_length_and_time():
    t, pos = polyline_track([(0.0, 0.0)] + SQUARE)
    m = path_metrics(t, pos, (0.0, 0.0), SQUARE, 2.0, 5.0, 3.0)
    assert m.cross_track_max_m < 1e-6 and m.overshoot_max_m == 0.0, m
    assert m.path_length_m == pytest.approx(80.0)
    # from the last sample within 1 m of the start to the arrival at the last circle (2 m early)
    assert m.flown_s == pytest.approx(77.0 / 5.0, abs=0.05), m.flown_s
    assert m.expected_s == pytest.approx(80.0 / 5.0 + 5.0 / 3.0)


def test_a_parallel_offset_shows_as_cross_track_error():
    t, pos = polyline_track([(0.0, 0.0), (20.0, 0.0)], offset_east_m=0.5)
    m = path_metrics(t, pos, (0.0, 0.0), [(20.0, 0.0)], 2.0, 5.0, 3.0)
    assert m.cross_track_rms_m == pytest.approx(0.5, abs=1e-6) and m.cross_track_max_m == pytest.approx(0.5, abs=1e-6)


def test_running_wide_at_a_corner_is_overshoot():
    # comes in northward, runs 3 m past the corner (1 m beyond its 2 m circle), then heads for the next
    path = [(0.0, 0.0), (23.0, 0.0), (20.0, 20.0)]
    t, pos = polyline_track(path)
    m = path_metrics(t, pos, (0.0, 0.0), [(20.0, 0.0), (20.0, 20.0)], 2.0, 5.0, 3.0)
    # farthest point still past the corner and not yet 2 m along the next leg: f = 0.1 of the way
    # (22.7, 2.0), sqrt(2.7^2 + 2^2) = 3.36 m from the corner, 1.36 m outside its circle
    assert m.overshoot_m[0] == pytest.approx(np.hypot(2.7, 2.0) - 2.0, abs=0.05), m.overshoot_m


def test_a_waypoint_never_reached_is_an_error():
    t, pos = polyline_track([(0.0, 0.0), (10.0, 0.0)])
    with pytest.raises(PathMetricsError, match="waypoint 1"):
        path_metrics(t, pos, (0.0, 0.0), [(20.0, 0.0)], 2.0, 5.0, 3.0)


def test_expected_time_short_and_long_legs():
    assert expected_time_s(100.0, 5.0, 2.5) == pytest.approx(22.0)
    assert expected_time_s(4.0, 5.0, 1.0) == pytest.approx(4.0)   # triangular profile: 2 sqrt(L / a)
