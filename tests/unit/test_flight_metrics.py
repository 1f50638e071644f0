"""fleet.flight_metrics against trajectories whose figures are known in closed form."""

import math

import numpy as np
import pytest

from fleet.flight_metrics import (
    CALM_AIR_BOUNDS,
    FlightBounds,
    MetricsError,
    StepTimes,
    bound_failures,
    compute_flight_metrics,
)

DT_S = 0.01
STEPS = StepTimes(takeoff_command_s=1.0, hover_start_s=10.0, hover_end_s=20.0, land_command_s=20.0)


def synthetic_flight():
    """Ground at z = 0.5 m NED (origin not at 0), climb 1 m/s to 10.4 m, hover on a circle, land off-centre."""
    t = np.arange(0.0, 40.0 + DT_S / 2, DT_S)
    origin = np.array([2.0, -3.0, 0.5])
    pos = np.tile(origin, (t.size, 1))
    climb = (t > 1.0) & (t <= 11.4)
    pos[climb, 2] = origin[2] - (t[climb] - 1.0)  # 1 m/s up from the command
    # after the climb: 0.4 m above target, then straight at 10 m from t = 12 s
    pos[(t > 11.4) & (t < 12.0), 2] = origin[2] - 10.4
    hover = t >= 12.0
    radius_m = 0.2
    pos[hover, 0] = origin[0] + radius_m * np.cos(t[hover])
    pos[hover, 1] = origin[1] + radius_m * np.sin(t[hover])
    pos[hover, 2] = origin[2] - 10.0
    # vertical oscillation of amplitude 0.1 m on the hover window: RMS 0.1/sqrt(2) over whole periods
    window = (t >= 10.0) & (t <= 20.0)
    pos[window & hover, 2] += 0.1 * np.sin(2 * np.pi * 1.0 * t[window & hover])
    landed = t >= 30.0
    pos[landed] = origin + np.array([0.3, 0.4, 0.0])  # 0.5 m away from the takeoff point
    return t, pos


def test_figures_match_the_constructed_trajectory():
    t, pos = synthetic_flight()
    m = compute_flight_metrics(t, pos, STEPS, target_alt_m=10.0, source="synthetic")
    # within 0.3 m of 10 m first at altitude 9.7 m: 9.7 s after the command (one sample of slack)
    assert abs(m.takeoff_time_s - 9.7) <= DT_S + 1e-9, m
    assert abs(m.overshoot_m - 0.4) < 1e-9, m
    assert m.landing_distance_m == pytest.approx(0.5, abs=1e-9), m
    # hover window 10..20 s: 10..11.4 climbing (alt 9..10.4), 11.4..12 at 10.4, 12..20 on the circle
    hover = (t >= 10.0) & (t <= 20.0)
    alt = 0.5 - pos[hover, 2]
    expected_v = math.sqrt(np.mean((alt - 10.0) ** 2))
    assert m.hover_rms_vertical_m == pytest.approx(expected_v, rel=1e-12), m
    circle_share = np.mean(t[hover] >= 12.0)
    expected_h = math.sqrt(circle_share * 0.2**2)
    assert m.hover_rms_horizontal_m == pytest.approx(expected_h, rel=1e-9), m


def test_never_reaching_the_target_gives_nan_time():
    t, pos = synthetic_flight()
    m = compute_flight_metrics(t, pos, STEPS, target_alt_m=20.0, source="synthetic")
    assert math.isnan(m.takeoff_time_s), m
    assert m.overshoot_m == 0.0, m
    assert "never within" in m.lines()[1]


def test_samples_out_of_order_are_sorted():
    t, pos = synthetic_flight()
    rng = np.random.default_rng(3)
    order = rng.permutation(t.size)
    a = compute_flight_metrics(t, pos, STEPS, 10.0, "synthetic")
    b = compute_flight_metrics(t[order], pos[order], STEPS, 10.0, "synthetic")
    assert a == b


def test_trajectory_not_covering_the_flight_is_refused():
    t, pos = synthetic_flight()
    with pytest.raises(MetricsError, match="takeoff command"):
        compute_flight_metrics(t[t > 2.0], pos[t > 2.0], STEPS, 10.0, "synthetic")
    with pytest.raises(MetricsError, match="before the land command"):
        compute_flight_metrics(t[t < 15.0], pos[t < 15.0], STEPS, 10.0, "synthetic")
    with pytest.raises(MetricsError, match=r"\(N, 3\)"):
        compute_flight_metrics(t, pos[:, :2], STEPS, 10.0, "synthetic")


def test_bounds_name_every_figure_outside_them():
    t, pos = synthetic_flight()
    m = compute_flight_metrics(t, pos, STEPS, 10.0, "synthetic")
    # takeoff 9.7 s > 8 s; vertical RMS 0.222 m (the climb through the window) > 0.2 m; overshoot
    # 0.4 m < 0.5 m, horizontal RMS 0.179 m <= 0.3 m and landing 0.5 m <= 0.5 m pass
    assert m.hover_rms_vertical_m > 0.2 and m.hover_rms_horizontal_m < 0.3, m
    assert bound_failures(m, CALM_AIR_BOUNDS) == [
        f"takeoff time {m.takeoff_time_s:.2f} s > 8 s",
        f"hover vertical RMS {m.hover_rms_vertical_m:.3f} m > 0.2 m",
    ]
    strict = FlightBounds(takeoff_time_s=10.0, overshoot_m=0.4, hover_rms_horizontal_m=0.01,
                          hover_rms_vertical_m=10.0, landing_distance_m=0.4)
    failures = bound_failures(m, strict)
    assert [f.split()[0] + " " + f.split()[1] for f in failures] == ["overshoot 0.400", "hover horizontal", "landing distance"], failures
    never = compute_flight_metrics(t, pos, STEPS, 20.0, "synthetic")
    assert any(f.startswith("takeoff time nan") for f in bound_failures(never, CALM_AIR_BOUNDS))
