"""Wind: a constant mean vector plus seeded first-order Gauss-Markov turbulence (NED, m/s).

Each axis of the turbulence is an Ornstein-Uhlenbeck process with standard deviation sigma and
correlation time T, advanced with its exact discretisation
    x[k+1] = a x[k] + sigma sqrt(1 - a^2) n[k],   a = exp(-dt / T),  n[k] ~ N(0, 1)
so the statistics do not depend on the step. It is the first-order (longitudinal) Dryden form
with T = L / V. Same seed and same dt sequence give the same wind, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# s: MIL-F-8785C low-altitude length scale L_u = h / (0.177 + 0.000823 h)^1.2 (h, L in ft)
# is 67 m at 10 m above ground; over a 10 m/s relative air speed that is T = L / V ~ 7 s.
DEFAULT_CORRELATION_TIME_S = 7.0


@njit(cache=True, fastmath=False)
def _advance_gauss_markov(state, noise, sigma, mean, a, dt_ok, out):
    """state <- a state + sigma sqrt(1 - a^2) noise; out <- mean + state."""
    b = math.sqrt(max(0.0, 1.0 - a * a))
    for k in range(3):
        if dt_ok:
            state[k] = a * state[k] + sigma[k] * b * noise[k]
        out[k] = mean[k] + state[k]


def _three(value, name: str, non_negative: bool) -> np.ndarray:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"Wind: {name} must be numbers, got {value!r}") from None
    if array.ndim == 0:
        array = np.full(3, float(array))
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"Wind: {name} must be a finite number or 3 finite numbers, got {value!r}")
    if non_negative and np.any(array < 0.0):
        raise ValueError(f"Wind: {name} must not be negative, got {value!r}")
    return array


class Wind:
    """Mean wind plus turbulence; `advance(dt_s)` returns the wind for the next step."""

    def __init__(self, mean_ned_m_s=(0.0, 0.0, 0.0), turbulence_m_s=0.0,
                 correlation_time_s: float = DEFAULT_CORRELATION_TIME_S, seed: int = 0) -> None:
        """mean_ned_m_s: 3 values, NED m/s. turbulence_m_s: standard deviation per NED axis
        (one number for all three, or three). correlation_time_s: T above. seed: int."""
        self.mean_ned_m_s = _three(mean_ned_m_s, "mean_ned_m_s", non_negative=False)
        self.turbulence_m_s = _three(turbulence_m_s, "turbulence_m_s", non_negative=True)
        if isinstance(correlation_time_s, bool) or not isinstance(correlation_time_s, (int, float)) \
                or not math.isfinite(correlation_time_s) or correlation_time_s <= 0.0:
            raise ValueError(f"Wind: correlation_time_s must be a positive number, "
                             f"got {correlation_time_s!r}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise ValueError(f"Wind: seed must be an int, got {seed!r}")
        self.correlation_time_s = float(correlation_time_s)
        self._rng = np.random.default_rng(seed)
        # start in the stationary distribution, so the first step is already turbulent
        self._state = self._rng.standard_normal(3) * self.turbulence_m_s
        self._noise = np.zeros(3)
        self._wind = self.mean_ned_m_s + self._state
        self._last_dt_s = -1.0
        self._a = 0.0
        self._steady = not np.any(self.turbulence_m_s)   # no turbulence: the mean, always

    def advance(self, dt_s: float) -> np.ndarray:
        """Wind (NED, m/s) after dt_s more seconds. Returns an internal buffer that the next
        call overwrites: copy it to keep it. Allocation-free for a repeated dt_s."""
        if dt_s != self._last_dt_s:
            if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
                raise ValueError(f"Wind.advance: dt_s must be a positive number, got {dt_s!r}")
            self._a = math.exp(-float(dt_s) / self.correlation_time_s)
            self._last_dt_s = dt_s
        if self._steady:       # the state stays 0: the mean (rewritten, in case a caller wrote)
            self._wind[:] = self.mean_ned_m_s
            return self._wind
        self._rng.standard_normal(out=self._noise)
        _advance_gauss_markov(self._state, self._noise, self.turbulence_m_s, self.mean_ned_m_s,
                              self._a, True, self._wind)
        return self._wind

    @property
    def current_ned_m_s(self) -> np.ndarray:
        """The wind returned by the last advance (copy), NED m/s."""
        return self._wind.copy()
