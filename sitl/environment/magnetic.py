"""Earth's magnetic field, NED, in gauss (1 gauss = 1e5 nT), from the World Magnetic Model.

`magnetic_field_ned_gauss(lat, lon, alt)` evaluates WMM2025 (NOAA NCEI / BGS; main field epoch
2025.0, degree and order 12) with NOAA's own `wmm-calculator` package (module `wmm`, which
ships the model's WMM.COF) at decimal year FIELD_EPOCH_YEAR unless told another year within
the model's validity [2025.0, 2030.0). The simulator evaluates it once, when the sensor suite
is built, never in the loop.

Altitude: height above the WGS84 ellipsoid, as `wmm-calculator` means it with msl=False (its
msl=True conversion is dropped in 1.4.4: the result is the same as msl=False). The home
altitude the sensor suite passes is above mean sea level (sitl/geo.py) and goes in as it is:
at PX4's default home the geoid lies 47 m above the ellipsoid (geomaglib's 15-arc-minute geoid
grid), which moves the field by 1.1 nT (2e-5 of it), far below the magnetometer's 6.3e-3 gauss
noise per sample.

For the default home (PX4's, 47.397742 N 8.545594 E, 488 m) at 2026.0, wmm-calculator 1.4.4
gives
    north X = 21523.13 nT, east Y = 1334.04 nT, down Z = 43289.98 nT
    (declination +3.547 deg, inclination 63.520 deg, total 48363.69 nT),
kept as HOME_FIELD_NED_GAUSS (EKF2_MAG_DECL's default is its declination).

The package is imported inside the function: its import costs about 0.1 s (geomaglib builds a
15-arc-minute geoid grid from a Python literal), which `import sitl.lockstep` and the command
line need not pay; the first evaluation in a process, import included, takes 0.13-0.19 s, each
further one about 7 ms.
"""

from __future__ import annotations

import math

import numpy as np

FIELD_EPOCH_YEAR = 2026.0  # decimal year the field is evaluated for by default
HOME_FIELD_NED_GAUSS = (0.2152313, 0.0133404, 0.4328998)  # WMM2025, default home, 2026.0
HOME_FIELD_SOURCE = ("WMM2025 (NOAA NCEI/BGS), epoch 2025.0 evaluated at 2026.0, "
                     "47.397742 N 8.545594 E 488 m: X 21523.13 nT, Y 1334.04 nT, Z 43289.98 nT "
                     "(NOAA wmm-calculator 1.4.4)")
# The model's validity, [epoch, epoch + 5 years): the WMM2025 Technical Report (NOAA NCEI /
# BGS, Dec 2024) and the header of wmm-calculator's WMM.COF ("2025.0 WMM-2025"); the package
# refuses 2030.0 itself. tests/unit/test_environment.py checks the package's epoch is this one.
WMM_EPOCH_YEAR = 2025.0
WMM_VALID_UNTIL_YEAR = 2030.0  # exclusive
LON_RANGE_DEG = (-180.0, 360.0)  # what wmm-calculator accepts (its check_coords)
ALT_RANGE_M = (-1000.0, 100_000.0)  # m above the ellipsoid: ground to the edge of space
_NT_PER_GAUSS = 1e5


def _check_position(lat_deg, lon_deg, alt_m, decimal_year) -> None:
    for name, value in (("lat_deg", lat_deg), ("lon_deg", lon_deg), ("alt_m", alt_m),
                        ("decimal_year", decimal_year)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"magnetic field: {name} must be a finite number, got {value!r}")
    if not -90.0 <= lat_deg <= 90.0:
        raise ValueError(f"magnetic field: lat_deg must lie in [-90, 90], got {lat_deg}")
    if not LON_RANGE_DEG[0] <= lon_deg <= LON_RANGE_DEG[1]:
        raise ValueError(f"magnetic field: lon_deg must lie in [{LON_RANGE_DEG[0]:g}, "
                         f"{LON_RANGE_DEG[1]:g}], got {lon_deg}")
    if not ALT_RANGE_M[0] <= alt_m <= ALT_RANGE_M[1]:
        raise ValueError(f"magnetic field: alt_m must lie in [{ALT_RANGE_M[0]:g}, "
                         f"{ALT_RANGE_M[1]:g}] m, got {alt_m}")
    if not WMM_EPOCH_YEAR <= decimal_year < WMM_VALID_UNTIL_YEAR:
        raise ValueError(f"magnetic field: decimal_year must lie in the WMM2025 validity "
                         f"[{WMM_EPOCH_YEAR}, {WMM_VALID_UNTIL_YEAR}), got {decimal_year}")


def magnetic_field_ned_gauss(lat_deg: float, lon_deg: float, alt_m: float,
                             decimal_year: float = FIELD_EPOCH_YEAR) -> np.ndarray:
    """Earth's main field (WMM2025, degree 12) at geodetic lat/lon (deg) and alt_m (m above
    the WGS84 ellipsoid), NED (geodetic north, east, down), gauss, shape (3,)."""
    _check_position(lat_deg, lon_deg, alt_m, decimal_year)
    import wmm  # about 0.1 s: see the module docstring

    model = wmm.wmm_calc()
    model.setup_env(float(lat_deg), float(lon_deg), float(alt_m), unit="m", msl=False)
    model.setup_time(dyear=float(decimal_year))
    north_nt, east_nt, down_nt = model.forward_base()
    return np.array([north_nt[0], east_nt[0], down_nt[0]]) / _NT_PER_GAUSS
