"""Closed-loop flights of the autopilot's FlightCore on the simulator's physics and sensors,
in process (no sockets). One standard flight per airframe and condition (flight_profile.py),
shared by the tests that check its figures; every figure is printed (pytest -s) and quoted in
the assertion messages."""
from __future__ import annotations

from functools import lru_cache

import pytest

from flight_profile import FlightFigures, fly_standard_profile, fly_transit
from fleet.flight_metrics import CALM_AIR_BOUNDS, WIND_HOVER_RMS_HORIZONTAL_M

AIRFRAMES = ("quad_x", "hex_x", "tri", "tcopter")
WIND_NED_M_S = (0.0, 5.0, 0.0)  # 5 m/s from the west
# MIL-F-8785C low-altitude model, light turbulence, W20 = 5 m/s: sigma_w = 0.1 W20 = 0.5 m/s,
# sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4 ~ 1.0 m/s at h ~ 30 ft.
TURBULENCE_M_S = (1.0, 1.0, 0.5)

# the project's bounds (fleet.flight_metrics), on this profile's figures
CLIMB_TIME_S = CALM_AIR_BOUNDS.takeoff_time_s             # within 0.3 m of 10 m within 8 s
CLIMB_OVERSHOOT_M = CALM_AIR_BOUNDS.overshoot_m           # overshoot below 0.5 m
HOVER_RMS_H_M = CALM_AIR_BOUNDS.hover_rms_horizontal_m    # hover 10 s, default noise
HOVER_RMS_V_M = CALM_AIR_BOUNDS.hover_rms_vertical_m
WIND_RMS_H_M = WIND_HOVER_RMS_HORIZONTAL_M                # 5 m/s wind
# Perfect sensors: the controllers' own error plus what the estimator's bias and tilt states
# learn in the climb transient (a few cm, decaying over tens of seconds; the tricopter, whose
# trim roll changes with thrust, shows it most).
PERFECT_HOVER_RMS_M = 0.1
# Navigation error budget: the simulated GPS wanders 0.3 m per horizontal axis (60 s) and the
# baro 5 Pa ~ 0.42 m (300 s) (sitl/sensors/params.py); no estimator can see these, so the truth
# may sit up to about 3 sigma from where the vehicle believes it is.
NAV_ERROR_H_M = 1.3
NAV_ERROR_V_M = 0.6
TOUCHDOWN_MARGIN_M_S = 0.3  # touchdown no faster than MPC_LAND_SPEED + this
LANDED_TILT_DEG = 10.0
BOUNCE_M = 0.2              # no hop higher than this after the first ground contact


@lru_cache(maxsize=None)
def flight(airframe: str, condition: str) -> FlightFigures:
    if condition == "perfect":
        figures = fly_standard_profile(airframe, noise=False)
    elif condition == "noise":
        figures = fly_standard_profile(airframe, noise=True)
    else:
        figures = fly_standard_profile(airframe, noise=True, wind_ned_m_s=WIND_NED_M_S,
                                       turbulence_m_s=TURBULENCE_M_S)
    print("\n" + figures.report())
    return figures


@pytest.mark.parametrize("airframe", AIRFRAMES + ("quad_plus",))
def test_perfect_sensors_climb_hover_land(airframe):
    f = flight(airframe, "perfect")
    assert f.climb_time_within_s <= CLIMB_TIME_S and f.climb_overshoot_m < CLIMB_OVERSHOOT_M, f.report()
    assert f.hover_rms_h_m <= PERFECT_HOVER_RMS_M and f.hover_rms_v_m <= PERFECT_HOVER_RMS_M, f.report()
    assert f.landed_on_ground and f.landed_tilt_deg <= LANDED_TILT_DEG, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_step_climb_10_m_with_noise(airframe):
    f = flight(airframe, "noise")
    assert f.climb_est_time_within_s <= CLIMB_TIME_S, f.report()
    assert f.climb_est_overshoot_m < CLIMB_OVERSHOOT_M and f.climb_overshoot_m < CLIMB_OVERSHOOT_M, f.report()
    assert f.climb_nav_error_max_m <= NAV_ERROR_V_M, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_hover_10_s_with_noise(airframe):
    f = flight(airframe, "noise")
    assert f.hover_rms_h_m <= HOVER_RMS_H_M and f.hover_rms_v_m <= HOVER_RMS_V_M, f.report()
    assert f.control_rms_h_m <= HOVER_RMS_H_M and f.control_rms_v_m <= HOVER_RMS_V_M, f.report()
    assert f.nav_error_h_m <= NAV_ERROR_H_M and f.nav_error_v_m <= NAV_ERROR_V_M, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_hover_in_5_m_s_wind(airframe):
    f = flight(airframe, "wind")
    assert f.hover_rms_h_m <= WIND_RMS_H_M and f.control_rms_h_m <= WIND_RMS_H_M, f.report()


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_landing_with_noise(airframe):
    f = flight(airframe, "noise")
    from autopilot.control.params import CONTROL_PARAMS
    land_speed = next(p.default for p in CONTROL_PARAMS if p.name == "MPC_LAND_SPEED")
    assert f.touchdown_speed_m_s <= land_speed + TOUCHDOWN_MARGIN_M_S, f.report()
    assert f.landed_on_ground and f.landed_tilt_deg <= LANDED_TILT_DEG and f.bounce_m <= BOUNCE_M, f.report()


TRANSIT_NAV_ERROR_M = 1.5   # GPS drift budget plus what manoeuvres may add
TRANSIT_ARRIVAL_M = 0.5     # at the end of each 12 s leg
TRANSIT_HOME_M = 1.5        # back at the start, GPS drift included


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_transit_25_m_at_5_m_s_and_back(airframe):
    f = fly_transit(airframe)
    print("\n" + f.report())
    assert f.max_nav_error_h_m <= TRANSIT_NAV_ERROR_M, f.report()
    assert f.arrival_error_m <= TRANSIT_ARRIVAL_M and f.back_home_error_m <= TRANSIT_HOME_M, f.report()
    assert f.max_speed_m_s <= 5.0 * 1.15, f.report()
