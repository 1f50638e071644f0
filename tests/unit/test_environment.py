"""Gravity, ISA atmosphere, WMM2025 magnetic field and wind (sitl.environment)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from autopilot.estimator.params import ESTIMATOR_PARAMS
from sitl.environment import (GRAVITY_M_S2, HOME_FIELD_NED_GAUSS, Wind, geopotential_altitude_m, isa,
                              magnetic_field_ned_gauss)
from sitl.environment.magnetic import WMM_EPOCH_YEAR, WMM_VALID_UNTIL_YEAR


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


def test_home_field_constants_agree_with_the_model():
    # HOME_FIELD_NED_GAUSS and EKF2_MAG_DECL's default are written down once (wmm-calculator
    # 1.4.4, WMM2025 at 2026.0: X 21523.13, Y 1334.04, Z 43289.98 nT); the field the simulator
    # computes at PX4's default home must still be that one
    field = magnetic_field_ned_gauss(47.397742, 8.545594, 488.0)
    assert np.allclose(field, HOME_FIELD_NED_GAUSS, atol=2e-8), f"home field {field} G, kept {HOME_FIELD_NED_GAUSS} G"
    declination_deg = math.degrees(math.atan2(field[1], field[0]))
    decl_default_deg = next(p.default for p in ESTIMATOR_PARAMS if p.name == "EKF2_MAG_DECL")
    assert abs(declination_deg - decl_default_deg) < 1e-3, f"declination {declination_deg} deg, EKF2_MAG_DECL {decl_default_deg}"


# NOAA NCEI's published WMM2025 test values (WMM2025_TEST_VALUES.txt, released with the
# WMM2025 Technical Report and coefficient file): decimal year, height above the WGS84
# ellipsoid km, geodetic lat deg, lon deg, X north nT, Y east nT, Z down nT, declination deg,
# inclination deg, as printed (0.1 nT, 0.01 deg)
NOAA_WMM2025_TEST_VALUES = [
    (2025.0, 0.0, 80.0, 0.0, 6521.6, 145.9, 54791.5, 1.28, 83.21),
    (2025.0, 0.0, 0.0, 120.0, 39677.8, -109.6, -10580.2, -0.16, -14.93),
    (2025.0, 0.0, -80.0, 240.0, 6117.5, 15751.9, -52022.5, 68.78, -72.00),
    (2025.0, 100.0, 80.0, 0.0, 6216.0, 92.4, 52598.8, 0.85, 83.26),
    (2025.0, 100.0, 0.0, 120.0, 37688.6, -96.2, -10152.1, -0.15, -15.08),
    (2025.0, 100.0, -80.0, 240.0, 5907.6, 14780.3, -49540.7, 68.21, -72.19),
    (2027.5, 0.0, 80.0, 0.0, 6500.8, 294.5, 54869.4, 2.59, 83.24),
    (2027.5, 0.0, 0.0, 120.0, 39701.6, -167.4, -10381.8, -0.24, -14.65),
    (2027.5, 0.0, -80.0, 240.0, 6200.7, 15730.3, -51783.7, 68.49, -71.92),
    (2027.5, 100.0, 80.0, 0.0, 6196.7, 233.8, 52670.5, 2.16, 83.29),
    (2027.5, 100.0, 0.0, 120.0, 37711.5, -148.7, -9969.8, -0.23, -14.81),
    (2027.5, 100.0, -80.0, 240.0, 5984.0, 14760.1, -49317.7, 67.93, -72.10),
]
PRINTED_NT = 0.05 + 0.01  # half the printed unit of 0.1 nT, plus float slack
PRINTED_DEG = 0.005 + 0.001  # half the printed unit of 0.01 deg, plus slack


@pytest.mark.parametrize("year, height_km, lat, lon, x_nt, y_nt, z_nt, decl_deg, incl_deg", NOAA_WMM2025_TEST_VALUES)
def test_field_matches_noaa_wmm2025_test_values(year, height_km, lat, lon, x_nt, y_nt, z_nt, decl_deg, incl_deg):
    field_nt = magnetic_field_ned_gauss(lat, lon, height_km * 1000.0, year) * 1e5
    error_nt = field_nt - (x_nt, y_nt, z_nt)
    assert np.all(np.abs(error_nt) <= PRINTED_NT), f"{year} {height_km} km ({lat}, {lon}): {field_nt} nT, off by {error_nt}"
    north, east, down = field_nt
    decl = math.degrees(math.atan2(east, north))
    incl = math.degrees(math.atan2(down, math.hypot(north, east)))
    assert abs(decl - decl_deg) <= PRINTED_DEG and abs(incl - incl_deg) <= PRINTED_DEG, (decl, incl)


def test_the_package_carries_the_model_whose_validity_is_checked():
    import wmm

    coefficients = wmm.wmm_calc().load_coeffs()
    assert (coefficients["model_name"], coefficients["epoch"]) == ("WMM-2025", WMM_EPOCH_YEAR), coefficients["model_name"]
    assert WMM_VALID_UNTIL_YEAR == WMM_EPOCH_YEAR + 5.0


def test_importing_the_simulator_does_not_load_the_field_package():
    # the package's import costs ~0.1 s; only building a sensor suite pays it
    probe = "import sys, sitl.lockstep; print(sorted({'wmm', 'geomaglib'} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]", f"importing sitl.lockstep loaded {done.stdout.strip()}"


@pytest.mark.parametrize("args", [(95.0, 0.0, 0.0), (0.0, 400.0, 0.0), (0.0, -181.0, 0.0), (0.0, 0.0, 2e6),
                                  (math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, 0.0, 2040.0),
                                  (0.0, 0.0, 0.0, 2030.0), (0.0, 0.0, 0.0, 2024.9), ("47", 8.5, 488.0)])
def test_field_rejects_bad_positions(args):
    with pytest.raises(ValueError, match="magnetic field: "):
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
