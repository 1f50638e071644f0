"""Earth's magnetic field, NED, in gauss (1 gauss = 1e5 nT), from the World Magnetic Model.

`magnetic_field_ned_gauss(lat, lon, alt)` evaluates WMM2025 (NOAA NCEI / BGS; main field epoch
2025.0, degree and order 12, coefficients in wmm2025_coefficients.py) at decimal year
FIELD_EPOCH_YEAR unless told another year within the model's validity (2025.0-2030.0). The
home altitude is taken as height above the WGS84 ellipsoid (the geoid separation, ~50 m in
central Europe, changes the field by about 1 nT).

For the default home (PX4's, 47.397742 N 8.545594 E, 488 m) at 2026.0, NOAA's own
`wmm-calculator` 1.4.4 (and `pygeomag` 1.1.0 with WMM_2025.COF) give
    north X = 21523.13 nT, east Y = 1334.04 nT, down Z = 43289.98 nT
    (declination +3.547 deg, inclination 63.520 deg, total 48363.69 nT),
kept as HOME_FIELD_NED_GAUSS; the tests check this module reproduces them.

`dipole_field_ned_gauss` is the degree-1 part alone (a tilted dipole), for comparison: at the
default home it is 17 deg off in declination, which is why the full model is used.
"""

from __future__ import annotations

import math

import numpy as np

from . import wmm2025_coefficients as wmm

FIELD_EPOCH_YEAR = 2026.0  # decimal year the field is evaluated for by default
HOME_FIELD_NED_GAUSS = (0.2152313, 0.0133404, 0.4328998)  # WMM2025, default home, 2026.0
HOME_FIELD_SOURCE = ("WMM2025 (NOAA NCEI/BGS), epoch 2025.0 evaluated at 2026.0, "
                     "47.397742 N 8.545594 E 488 m: X 21523.13 nT, Y 1334.04 nT, Z 43289.98 nT "
                     "(NOAA wmm-calculator 1.4.4)")
MAX_ABS_LAT_DEG = 89.99  # deg: the spherical-harmonic sums are singular at the poles
WGS84_A_M = 6378137.0  # m, WGS84 semi-major axis
WGS84_F = 1.0 / 298.257223563  # WGS84 flattening
_NT_PER_GAUSS = 1e5


def _check_position(lat_deg, lon_deg, alt_m, decimal_year) -> None:
    for name, value in (("lat_deg", lat_deg), ("lon_deg", lon_deg), ("alt_m", alt_m),
                        ("decimal_year", decimal_year)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"magnetic field: {name} must be a finite number, got {value!r}")
    if not -MAX_ABS_LAT_DEG <= lat_deg <= MAX_ABS_LAT_DEG:
        raise ValueError(f"magnetic field: lat_deg must lie in [-{MAX_ABS_LAT_DEG}, "
                         f"{MAX_ABS_LAT_DEG}], got {lat_deg}")
    if not -1000.0 <= alt_m <= 100_000.0:
        raise ValueError(f"magnetic field: alt_m must lie in [-1000, 100000] m, got {alt_m}")
    if not wmm.EPOCH_YEAR <= decimal_year <= wmm.VALID_UNTIL_YEAR:
        raise ValueError(f"magnetic field: decimal_year must lie in the WMM2025 validity "
                         f"[{wmm.EPOCH_YEAR}, {wmm.VALID_UNTIL_YEAR}], got {decimal_year}")


def _geocentric(lat_deg: float, alt_m: float) -> tuple[float, float]:
    """(geocentric latitude rad, radius m) of a point at geodetic latitude and WGS84 height."""
    e2 = WGS84_F * (2.0 - WGS84_F)
    lat = math.radians(lat_deg)
    sin_lat = math.sin(lat)
    prime_vertical = WGS84_A_M / math.sqrt(1.0 - e2 * sin_lat * sin_lat)
    p = (prime_vertical + alt_m) * math.cos(lat)
    z = (prime_vertical * (1.0 - e2) + alt_m) * sin_lat
    radius = math.hypot(p, z)
    return math.asin(z / radius), radius


def _schmidt_legendre(max_degree: int, x: float) -> tuple[list[list[float]], list[list[float]]]:
    """Schmidt semi-normalised P_n^m(x) and (1 - x^2) dP_n^m/dx for x = sin(latitude)."""
    size = max_degree + 1
    p = [[0.0] * size for _ in range(size)]  # unnormalised, no Condon-Shortley phase
    c2 = max(0.0, 1.0 - x * x)
    c = math.sqrt(c2)
    p[0][0] = 1.0
    for m in range(1, size):
        p[m][m] = (2 * m - 1) * c * p[m - 1][m - 1]
    for m in range(size - 1):
        p[m + 1][m] = (2 * m + 1) * x * p[m][m]
    for m in range(size):
        for n in range(m + 2, size):
            p[n][m] = ((2 * n - 1) * x * p[n - 1][m] - (n + m - 1) * p[n - 2][m]) / (n - m)
    schmidt = [[0.0] * size for _ in range(size)]
    dp = [[0.0] * size for _ in range(size)]
    for n in range(size):
        for m in range(n + 1):
            factor = 1.0 if m == 0 else math.sqrt(2.0 * math.factorial(n - m) / math.factorial(n + m))
            schmidt[n][m] = factor * p[n][m]
            lower = p[n - 1][m] if n - 1 >= m else 0.0
            dp[n][m] = factor * ((n + m) * lower - n * x * p[n][m])
    return schmidt, dp


def _spherical_harmonic_field(lat_c: float, lon: float, radius_m: float, decimal_year: float,
                              max_degree: int) -> tuple[float, float, float]:
    """(X', Y', Z') in nT along geocentric north, east, down."""
    x = math.sin(lat_c)
    cos_lat = math.cos(lat_c)
    p, dp_c2 = _schmidt_legendre(max_degree, x)
    years = decimal_year - wmm.EPOCH_YEAR
    ratio = wmm.REFERENCE_RADIUS_M / radius_m
    north = east = down = 0.0
    for n, m, g0, h0, g_dot, h_dot in wmm.COEFFICIENTS:
        if n > max_degree:
            continue
        g = g0 + g_dot * years
        h = h0 + h_dot * years
        scale = ratio ** (n + 2)
        cos_m = math.cos(m * lon)
        sin_m = math.sin(m * lon)
        along = g * cos_m + h * sin_m
        dp_dlat = dp_c2[n][m] / cos_lat  # dP/dlat = cos(lat) dP/dx = (1 - x^2) dP/dx / cos(lat)
        north -= scale * along * dp_dlat
        east += scale * m * (g * sin_m - h * cos_m) * p[n][m] / cos_lat
        down -= (n + 1) * scale * along * p[n][m]
    return north, east, down


def _field_ned_gauss(lat_deg, lon_deg, alt_m, decimal_year, max_degree) -> np.ndarray:
    _check_position(lat_deg, lon_deg, alt_m, decimal_year)
    lat_c, radius = _geocentric(float(lat_deg), float(alt_m))
    north_c, east, down_c = _spherical_harmonic_field(lat_c, math.radians(lon_deg), radius,
                                                      float(decimal_year), max_degree)
    # rotate from geocentric to geodetic north/down by the latitude difference
    psi = lat_c - math.radians(lat_deg)
    north = north_c * math.cos(psi) - down_c * math.sin(psi)
    down = north_c * math.sin(psi) + down_c * math.cos(psi)
    return np.array([north, east, down]) / _NT_PER_GAUSS


def magnetic_field_ned_gauss(lat_deg: float, lon_deg: float, alt_m: float,
                             decimal_year: float = FIELD_EPOCH_YEAR) -> np.ndarray:
    """Earth's main field (WMM2025, degree 12) at a geodetic position, NED, gauss."""
    return _field_ned_gauss(lat_deg, lon_deg, alt_m, decimal_year, wmm.MAX_DEGREE)


def dipole_field_ned_gauss(lat_deg: float, lon_deg: float, alt_m: float,
                           decimal_year: float = FIELD_EPOCH_YEAR) -> np.ndarray:
    """The degree-1 (tilted dipole) part of WMM2025 alone, NED, gauss."""
    return _field_ned_gauss(lat_deg, lon_deg, alt_m, decimal_year, 1)
