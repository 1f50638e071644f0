"""The demo flight (arm, take off to 10 m, hover 10 s, land, auto-disarm) of every airframe in
calm air and in a 5 m/s wind, flown in process by the commander and measured on the ground
truth against fleet.flight_metrics' bounds: the figures `sitl demo` checks, per airframe. The
full stack flies it once per outside client (tests/integration: test_stack_demo,
test_gcs_scripts, test_flight_clients)."""
from __future__ import annotations

from functools import lru_cache

import pytest

from fleet.flight_metrics import CALM_AIR_BOUNDS, WIND_HOVER_RMS_HORIZONTAL_M, bound_failures
from takeoff_hover_land import MeasuredFlight, fly_takeoff_hover_land

AIRFRAMES = ("quad_x", "hex_x", "tri", "tcopter")
WIND_NED_M_S = (5.0, 0.0, 0.0)  # 5 m/s from the south blowing north (air velocity NED), as `sitl run --wind 5,0,0`


@lru_cache(maxsize=None)
def flown(airframe: str, wind: bool) -> MeasuredFlight:
    flight = fly_takeoff_hover_land(airframe, WIND_NED_M_S if wind else (0.0, 0.0, 0.0))
    print("\n" + flight.report())
    return flight


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_calm_air_flight_meets_the_bounds(airframe):
    f = flown(airframe, wind=False)
    assert bound_failures(f.metrics, CALM_AIR_BOUNDS) == [], f.report()
    assert f.disarmed, f"not disarmed after landing: {f.report()}; events {f.events[-6:]}"


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_hover_in_a_5_m_s_wind(airframe):
    f = flown(airframe, wind=True)
    rms_m = f.metrics.hover_rms_horizontal_m
    assert rms_m <= WIND_HOVER_RMS_HORIZONTAL_M, (
        f"horizontal RMS {rms_m:.3f} m > {WIND_HOVER_RMS_HORIZONTAL_M} m in wind: {f.report()}")
    assert f.disarmed, f"not disarmed after landing: {f.report()}; events {f.events[-6:]}"
