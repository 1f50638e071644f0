"""Gravity, ISA atmosphere, WMM2025 magnetic field and wind (sitl.environment)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.environment import (GRAVITY_M_S2, HOME_FIELD_NED_GAUSS, Wind, dipole_field_ned_gauss,
                              geopotential_altitude_m, isa, magnetic_field_ned_gauss)


def test_standard_gravity():
    assert GRAVITY_M_S2 == 9.80665


# U.S. Standard Atmosphere 1976, Table I (geometric altitude): pressure Pa, temperature K,
# density kg/m^3 as printed (5 significant figures)
USSA76_TABLE = [
    (0.0, 101325.0, 288.150, 1.2250),
    (1000.0, 89876.0, 281.651, 1.1117),
    (5000.0, 54048.0, 255.676, 0.73643),
    (11000.0, 22700.0, 216.774, 0.36480),
    (20000.0, 5529.3, 216.650, 0.088910),
    (32000.0, 889.06, 228.490, 0.013555),
    (50000.0, 79.779, 270.650, 0.0010269),
    (86000.0, 0.37338, 186.946, 6.958e-6),
    (-1000.0, 113930.0, 294.651, 1.3470),
]


@pytest.mark.parametrize("alt_m, p_pa, t_k, rho", USSA76_TABLE)
def test_isa_matches_us_standard_atmosphere_table(alt_m, p_pa, t_k, rho):
    state = isa(alt_m)
    assert abs(state.pressure_pa / p_pa - 1.0) < 1e-4, f"{alt_m} m: p {state.pressure_pa} vs {p_pa}"
    assert abs(state.temperature_k - t_k) < 2e-3, f"{alt_m} m: T {state.temperature_k} vs {t_k}"
    assert abs(state.density_kg_m3 / rho - 1.0) < 1e-4, \
        f"{alt_m} m: rho {state.density_kg_m3} vs {rho}"


def test_isa_is_continuous_at_layer_boundaries():
    for h_geopotential in (11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0):
        z = 6356766.0 * h_geopotential / (6356766.0 - h_geopotential)
        below, above = isa(z - 1e-6), isa(z + 1e-6)
        assert abs(below.pressure_pa / above.pressure_pa - 1.0) < 1e-9, f"jump at {h_geopotential}"
        assert abs(below.temperature_k - above.temperature_k) < 1e-6
    assert abs(geopotential_altitude_m(11019.1) - 11000.0) < 0.1


@pytest.mark.parametrize("bad", [math.nan, -6000.0, 90000.0, "100", None, True])
def test_isa_rejects_bad_altitudes(bad):
    with pytest.raises((ValueError, TypeError)):
        isa(bad)


def test_home_field_matches_wmm2025_calculator():
    field = magnetic_field_ned_gauss(47.397742, 8.545594, 488.0)
    # NOAA wmm-calculator 1.4.4, WMM2025 at 2026-01-01: X 21523.13, Y 1334.04, Z 43289.98 nT
    expected = np.array([21523.13, 1334.04, 43289.98]) * 1e-5
    assert np.allclose(field, expected, atol=2e-8), f"home field {field} G, WMM {expected} G"
    assert np.allclose(field, HOME_FIELD_NED_GAUSS, atol=2e-8)
    declination_deg = math.degrees(math.atan2(field[1], field[0]))
    assert abs(declination_deg - 3.547) < 1e-3, f"declination {declination_deg}"


# NOAA wmm-calculator 1.4.4 (WMM2025, 2026-01-01, height above the WGS84 ellipsoid), nT
WMM_REFERENCE_POINTS = [
    (-33.9, 18.4, 0.0, (9551.823, -4780.901, -22616.870)),  # Cape Town
    (64.1, -21.9, 100.0, (12995.063, -2583.660, 50866.264)),  # Reykjavik
    (-77.8, 166.7, 50.0, (-8124.637, 6803.453, -61063.897)),  # McMurdo
    (0.0, -60.0, 3000.0, (25263.165, -7625.043, 4258.959)),  # equator, South America
    (35.7, 139.7, 40.0, (30116.387, -4185.267, 35670.192)),  # Tokyo
]


@pytest.mark.parametrize("lat, lon, alt, xyz_nt", WMM_REFERENCE_POINTS)
def test_field_elsewhere_matches_wmm2025_calculator(lat, lon, alt, xyz_nt):
    field_nt = magnetic_field_ned_gauss(lat, lon, alt) * 1e5
    assert np.allclose(field_nt, xyz_nt, atol=0.01), f"({lat}, {lon}): {field_nt} nT vs {xyz_nt}"


def test_dipole_alone_is_a_poor_fit_in_europe():
    dipole = dipole_field_ned_gauss(47.397742, 8.545594, 488.0)
    declination_deg = math.degrees(math.atan2(dipole[1], dipole[0]))
    assert -15.0 < declination_deg < -12.0, f"dipole declination {declination_deg}"
    strength = np.linalg.norm(dipole)
    assert 0.45 < strength < 0.51, f"dipole strength {strength} G"


@pytest.mark.parametrize("args", [(95.0, 0.0, 0.0), (0.0, 0.0, 2e6), (math.nan, 0.0, 0.0),
                                  (0.0, 0.0, 0.0, 2040.0)])
def test_field_rejects_bad_positions(args):
    with pytest.raises(ValueError):
        magnetic_field_ned_gauss(*args)


def test_wind_without_turbulence_is_the_mean():
    wind = Wind((3.0, -1.0, 0.5), turbulence_m_s=0.0, seed=1)
    for _ in range(10):
        assert np.array_equal(wind.advance(0.004), [3.0, -1.0, 0.5])


def test_wind_is_seeded_and_deterministic():
    def series(seed):
        wind = Wind((1.0, 0.0, 0.0), turbulence_m_s=(1.0, 1.0, 0.3), seed=seed)
        return np.array([wind.advance(0.004).copy() for _ in range(500)])

    assert np.array_equal(series(5), series(5))
    assert not np.array_equal(series(5), series(6))


def test_wind_turbulence_statistics():
    sigma, tau = 1.5, 2.0
    wind = Wind((2.0, 0.0, 0.0), turbulence_m_s=sigma, correlation_time_s=tau, seed=11)
    dt = 0.05
    samples = np.array([wind.advance(dt).copy() for _ in range(200_000)])  # 10000 s
    gust = samples - np.array([2.0, 0.0, 0.0])
    std = gust.std(axis=0)
    lag = int(round(tau / dt))
    corr = np.mean(gust[:-lag] * gust[lag:], axis=0) / gust.var(axis=0)
    assert np.all(np.abs(std / sigma - 1.0) < 0.05), f"std {std}, expected {sigma}"
    assert np.all(np.abs(gust.mean(axis=0)) < 0.15), f"mean gust {gust.mean(axis=0)}"
    assert np.all(np.abs(corr - math.exp(-1.0)) < 0.06), f"corr at T {corr}, expected e^-1"


@pytest.mark.parametrize("kwargs", [
    {"mean_ned_m_s": (1.0, 2.0)},
    {"mean_ned_m_s": (math.nan, 0.0, 0.0)},
    {"turbulence_m_s": -1.0},
    {"correlation_time_s": 0.0},
    {"seed": 1.5},
])
def test_wind_rejects_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        Wind(**kwargs)
    with pytest.raises(ValueError):
        Wind().advance(-0.1)
