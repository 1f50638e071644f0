"""End-to-end flight quality against the simulator's ground truth, every airframe, calm and windy.

Each case starts its own --speed 0 stack (its own ports), flies arm -> take off to 10 m ->
hover 10 s -> land through the GCS port (gcs_scripts.takeoff_hover_land.fly) and checks the
project's bounds: takeoff within 0.3 m of 10 m within 8 s of the command, overshoot below
0.5 m, hover horizontal RMS at most 0.3 m (1 m in a 5 m/s wind) and vertical at most 0.2 m,
landing within 0.5 m of the takeoff point, then the automatic disarm.
"""

import pytest

from stack_support import fast_stack_config
from fleet.demo_flight import fly_measured
from fleet.flight_metrics import CALM_AIR_BOUNDS, WIND_HOVER_RMS_HORIZONTAL_M
from fleet.stack import Stack

AIRFRAMES = ["quad_x", "hex_x", "tri", "tcopter"]
ALT_M = 10.0
HOVER_S = 10.0
WIND_NED_M_S = "5,0,0"  # 5 m/s from the south blowing north (air velocity NED)


def fly_case(slot, tmp_path, airframe, sim_args=()):
    config = fast_stack_config(slot, tmp_path, airframe=airframe, sim_args=tuple(sim_args))
    with Stack(config, progress=print) as stack:
        result = fly_measured(stack, ALT_M, HOVER_S)
    print(f"{airframe} {' '.join(sim_args) or 'calm'}:")
    for line in result.summary_lines():
        print(f"  {line}")
    return result


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_calm_air_flight_meets_the_bounds(tmp_path, airframe):
    result = fly_case(20 + AIRFRAMES.index(airframe), tmp_path, airframe)
    m, b = result.metrics, CALM_AIR_BOUNDS
    assert m.source.startswith("ground truth"), m.source
    figures = "; ".join(result.summary_lines())
    assert m.takeoff_time_s <= b.takeoff_time_s, f"takeoff {m.takeoff_time_s:.2f} s > {b.takeoff_time_s} s: {figures}"
    assert m.overshoot_m < b.overshoot_m, f"overshoot {m.overshoot_m:.3f} m: {figures}"
    assert m.hover_rms_horizontal_m <= b.hover_rms_horizontal_m, f"horizontal RMS {m.hover_rms_horizontal_m:.3f} m: {figures}"
    assert m.hover_rms_vertical_m <= b.hover_rms_vertical_m, f"vertical RMS {m.hover_rms_vertical_m:.3f} m: {figures}"
    assert m.landing_distance_m <= b.landing_distance_m, f"landing {m.landing_distance_m:.3f} m off: {figures}"
    assert result.disarmed, f"not disarmed after landing: {figures}"


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_hover_in_a_5_m_s_wind(tmp_path, airframe):
    result = fly_case(30 + AIRFRAMES.index(airframe), tmp_path, airframe, ("--wind", WIND_NED_M_S))
    m = result.metrics
    figures = "; ".join(result.summary_lines())
    assert m.source.startswith("ground truth"), m.source
    assert m.hover_rms_horizontal_m <= WIND_HOVER_RMS_HORIZONTAL_M, (
        f"horizontal RMS {m.hover_rms_horizontal_m:.3f} m > {WIND_HOVER_RMS_HORIZONTAL_M} m in wind: {figures}")
    assert result.disarmed, f"not disarmed after landing: {figures}"
