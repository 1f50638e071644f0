"""Barometer: ISA static pressure at the vehicle's altitude, plus white noise and a slow drift.

Altitude AMSL is ``home_alt_m - down_m``. The pressure error (Pa) is white noise plus a
Gauss-Markov drift; ``pressure_alt`` is the altitude that error implies to first order,
``alt - error / (rho g)``, as the Gazebo barometer plugin reports it. Temperature is the ISA
temperature at that altitude. Figures in ``BarometerParams``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from sitl.sensors.noise import NormalStream, gauss_markov_coefficients
from sitl.sensors.params import BarometerParams

PA_PER_HPA = 100.0
KELVIN_AT_0_DEGC = 273.15  # K


class Barometer:
    """Static pressure (hPa), pressure altitude (m AMSL) and temperature (degC)."""

    __slots__ = (
        "_params",
        "_home_alt_m",
        "_isa",
        "_gravity_m_s2",
        "_stream",
        "_drift_pa",
        "_dt_us",
        "_phi",
        "_drift_step_pa",
    )

    def __init__(
        self,
        params: BarometerParams,
        home_alt_m: float,
        isa: Callable[[float], tuple[float, float, float]],
        gravity_m_s2: float,
        stream: NormalStream | None,
    ) -> None:
        """``isa(alt_m) -> (pressure_pa, temperature_k, density_kg_m3)``."""
        self._params = params
        self._home_alt_m = float(home_alt_m)
        self._isa = isa
        self._gravity_m_s2 = float(gravity_m_s2)
        self._stream = stream
        self._drift_pa = 0.0
        self._dt_us = 0
        self._phi = 1.0
        self._drift_step_pa = 0.0

    @property
    def drift_pa(self) -> float:
        """Current pressure drift, Pa."""
        return self._drift_pa

    def sample(self, dt_us: int, down_m: float) -> tuple[float, float, float, float]:
        """(abs_pressure hPa, diff_pressure hPa, pressure_alt m, temperature degC) at NED depth ``down_m``."""
        alt_m = self._home_alt_m - down_m
        pressure_pa, temperature_k, density_kg_m3 = self._isa(alt_m)
        stream = self._stream
        if stream is None:
            error_pa = 0.0
        else:
            if dt_us != self._dt_us:
                self._dt_us = dt_us
                p = self._params
                self._phi, self._drift_step_pa = gauss_markov_coefficients(
                    dt_us * 1e-6, p.drift_correlation_time_s, p.drift_sigma_pa
                )
            n_drift, n_white = stream.take(2)
            self._drift_pa = self._phi * self._drift_pa + self._drift_step_pa * n_drift
            error_pa = self._drift_pa + self._params.white_noise_pa * n_white
        pressure_alt_m = alt_m - error_pa / (density_kg_m3 * self._gravity_m_s2)
        return (
            (pressure_pa + error_pa) / PA_PER_HPA,
            0.0,
            pressure_alt_m,
            temperature_k - KELVIN_AT_0_DEGC,
        )


def check_isa_output(isa: Callable, alt_m: float) -> None:
    """Raise ValueError unless ``isa(alt_m)`` gives three finite positive numbers."""
    result = isa(alt_m)
    try:
        values = [float(v) for v in result]
    except (TypeError, ValueError):
        raise ValueError(f"isa({alt_m}) must return (pressure_pa, temperature_k, density), got {result!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"isa({alt_m}) must return 3 finite positive numbers, got {result!r}")
