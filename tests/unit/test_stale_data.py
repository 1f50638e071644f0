"""Stale sensor data (autopilot/estimator/stale_data.py), counted as PX4's DataValidator counts it."""
from __future__ import annotations

import math

import numpy as np

from autopilot.estimator.stale_data import VALUE_EQUAL_COUNT, StaleWatch


def _first_stale(watch, samples, in_air=True):
    return next((k for k, s in enumerate(samples) if watch.is_stale(s, in_air)), None)


def test_a_stuck_three_axis_sensor_is_stale_after_a_third_of_the_count():
    # the first sample sets the axes; then each repeat adds 3: 34 repeats make 102 > 100
    k = _first_stale(StaleWatch(3), [(0.2, -0.1, 0.4)] * 60)
    assert k == math.ceil((VALUE_EQUAL_COUNT + 1) / 3), k


def test_a_stuck_barometer_after_the_count_and_noise_never():
    assert _first_stale(StaleWatch(1), [(950.0,)] * 200) == VALUE_EQUAL_COUNT + 1
    rng = np.random.default_rng(1)
    assert _first_stale(StaleWatch(1), [(950.0 + rng.normal(0.0, 0.01),) for _ in range(1000)]) is None


def test_one_changing_axis_resets_and_the_ground_is_exempt():
    samples = [(1.0, 2.0, float(k % 2)) for k in range(300)]
    assert _first_stale(StaleWatch(3), samples) is None, "an axis that changes keeps the count low"
    assert _first_stale(StaleWatch(1), [(950.0,)] * 300, in_air=False) is None


def test_nan_samples_never_read_as_stale():
    assert _first_stale(StaleWatch(3), [(math.nan,) * 3] * 300) is None
