"""The estimator's GPS data checks (autopilot/estimator/gps_data_checks.py): a stale fix in the air,
a velocity the positions do not show; what passes: noise, a moving vehicle, a consistent ramp."""
from __future__ import annotations

import numpy as np

from autopilot.estimator.gps_data_checks import INCONSISTENT_M, STALE_FIXES, GpsDataChecks

FIX_US = 100_000                # 10 Hz


def _run(checks, n, pos_fn, vel_fn, raw_fn=None, in_air=True, seed=1):
    rng = np.random.default_rng(seed)
    results = []
    for k in range(n):
        t = k * FIX_US
        (north, east), (vn, ve) = pos_fn(t, rng), vel_fn(t, rng)
        raw = raw_fn(k) if raw_fn else (north, east, 0.0, vn, ve, 0.0)
        results.append(checks.check(t, raw, north, east, vn, ve, in_air))
    return results


def test_a_noisy_hover_and_a_steady_flight_pass():
    noisy = _run(GpsDataChecks(), 200, lambda t, r: r.normal(0.0, 0.5, 2), lambda t, r: r.normal(0.0, 0.1, 2))
    assert all(noisy), f"{noisy.count(False)} noisy fixes failed"
    moving = _run(GpsDataChecks(), 200, lambda t, r: (3.0 * t * 1e-6, -2.0 * t * 1e-6), lambda t, r: (3.0, -2.0))
    assert all(moving)


def test_a_stuck_fix_fails_after_stale_fixes_in_the_air_only():
    checks = GpsDataChecks()
    results = _run(checks, 30, lambda t, r: (1.0, 2.0), lambda t, r: (0.01, 0.0), raw_fn=lambda k: (1, 2, 3, 0, 0, 0))
    assert results.index(False) == STALE_FIXES - 1 and not any(results[STALE_FIXES:]), results
    assert "stale" in checks.problem
    on_ground = _run(GpsDataChecks(), 30, lambda t, r: (1.0, 2.0), lambda t, r: (0.0, 0.0),
                     raw_fn=lambda k: (1, 2, 3, 0, 0, 0), in_air=False)
    assert all(on_ground), "a vehicle at rest on the ground may repeat its fix (noise-free simulation)"


def test_a_velocity_the_positions_do_not_show_fails():
    checks = GpsDataChecks()
    results = _run(checks, 40, lambda t, r: r.normal(0.0, 0.3, 2), lambda t, r: (5.0, -8.0))
    assert not any(results[11:]), results
    assert "disagree" in checks.problem and f"{INCONSISTENT_M}" not in checks.problem


def test_a_consistent_ramp_and_a_step_once():
    ramp = _run(GpsDataChecks(), 100, lambda t, r: (1.0 * t * 1e-6, 0.0), lambda t, r: (1.0, 0.0))
    assert all(ramp), "a spoofer keeping position and velocity consistent passes"
    step = _run(GpsDataChecks(), 60, lambda t, r: (5.0 if t >= 3_000_000 else 0.0, 0.0) + r.normal(0.0, 0.1, 2),
                lambda t, r: (0.0, 0.0))
    failed = [k for k, ok in enumerate(step) if not ok]
    assert failed and min(failed) == 30 and max(failed) <= 40, failed
