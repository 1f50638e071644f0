"""Random streams and noise processes shared by the sensor models.

Every sensor draws from its own numpy Generator, derived from the suite seed and a fixed
stream number, so adding a sensor (or drawing more from one) never changes another sensor's
noise. Normals are generated in blocks and handed out as Python floats: the sensor hot path
then does scalar arithmetic with no per-sample numpy call.

Bias processes are first-order Gauss-Markov, discretised exactly for the actual sample period
(Maybeck, Stochastic Models, Estimation and Control, eq. 4-114; the same discretisation as the
PX4-SITL_gazebo-classic IMU plugin).
"""

from __future__ import annotations

import math
import operator

import numpy as np

# Stream numbers: fixed per sensor, never reused, so each sensor's noise depends only on the seed.
STREAM_IMU = 1
STREAM_MAGNETOMETER = 2
STREAM_BAROMETER = 3
STREAM_GPS = 4

_BLOCK_SIZE = 4096  # normals generated per numpy call (about 200 HIL_SENSOR samples)


def validate_seed(seed) -> int:
    """The seed as a non-negative int, or ValueError."""
    if isinstance(seed, bool):
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    try:
        value = operator.index(seed)
    except TypeError:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}") from None
    if value < 0:
        raise ValueError(f"seed must be a non-negative integer, got {value}")
    return value


def sensor_generator(seed: int, stream: int) -> np.random.Generator:
    """The Generator of one sensor: a child of ``seed`` keyed by its fixed stream number."""
    sequence = np.random.SeedSequence(entropy=validate_seed(seed), spawn_key=(stream,))
    return np.random.Generator(np.random.PCG64(sequence))


class NormalStream:
    """Standard normal draws from one Generator, produced in blocks, consumed as floats."""

    __slots__ = ("_rng", "_buffer", "_next")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._buffer: list[float] = []
        self._next = 0

    def take(self, count: int) -> list[float]:
        """The next ``count`` standard normals, in draw order."""
        start = self._next
        end = start + count
        if end > len(self._buffer):
            rest = self._buffer[start:]
            self._buffer = rest + self._rng.standard_normal(_BLOCK_SIZE).tolist()
            start, end = 0, count
        self._next = end
        return self._buffer[start:end]


def gauss_markov_coefficients(dt_s: float, tau_s: float, stationary_sigma: float) -> tuple[float, float]:
    """Exact discretisation of ``db/dt = -b/tau + w`` over ``dt_s``.

    Returns ``(phi, sigma_step)`` for ``b[k+1] = phi * b[k] + sigma_step * n``, n ~ N(0, 1),
    where ``stationary_sigma`` is the process's steady-state standard deviation. A correlation
    time of 0 is the white limit (tau -> 0+: phi -> 0, sigma_step -> stationary_sigma), given
    exactly: ``(0.0, stationary_sigma)``, no memory and the full sigma every sample.
    """
    if not tau_s >= 0.0 or not math.isfinite(tau_s):
        raise ValueError(f"correlation time must be a finite number >= 0 s, got {tau_s!r}")
    if tau_s == 0.0:
        return 0.0, stationary_sigma
    phi = math.exp(-dt_s / tau_s)
    sigma_step = stationary_sigma * math.sqrt(-math.expm1(-2.0 * dt_s / tau_s))
    return phi, sigma_step


def stationary_sigma_from_random_walk(random_walk: float, tau_s: float) -> float:
    """Steady-state sigma of a Gauss-Markov bias whose driving noise density is ``random_walk``.

    The Gazebo / Kalibr convention: bias random walk sigma_b (unit/s/sqrt(Hz)) with correlation
    time tau has variance sigma_b^2 tau / 2.
    """
    return random_walk * math.sqrt(tau_s / 2.0)


class Vector3Noise:
    """White noise, a Gauss-Markov bias and a constant turn-on bias on a 3-axis sensor.

    ``corrupt`` adds, per axis, ``turn_on + b + noise_density / sqrt(dt) * n`` where b is the
    Gauss-Markov bias stepped over dt. With ``stream=None`` the sensor is exact.
    """

    __slots__ = (
        "_stream",
        "_noise_density",
        "_bias_sigma",
        "_tau_s",
        "_turn_on",
        "_bias",
        "_dt_us",
        "_phi",
        "_bias_step_sigma",
        "_white_sigma",
    )

    def __init__(
        self,
        noise_density: float,
        bias_random_walk: float,
        bias_correlation_time_s: float,
        turn_on_bias_sigma: float,
        stream: NormalStream | None,
    ) -> None:
        self._stream = stream
        self._noise_density = noise_density
        self._tau_s = bias_correlation_time_s
        self._bias_sigma = stationary_sigma_from_random_walk(bias_random_walk, bias_correlation_time_s)
        if stream is None:
            self._turn_on = [0.0, 0.0, 0.0]
        else:
            self._turn_on = [turn_on_bias_sigma * n for n in stream.take(3)]
        self._bias = [0.0, 0.0, 0.0]
        self._dt_us = 0
        self._phi = 1.0
        self._bias_step_sigma = 0.0
        self._white_sigma = 0.0

    @property
    def bias(self) -> np.ndarray:
        """Current total bias (turn-on + Gauss-Markov), shape (3,), in the sensor's unit."""
        return np.array(self._turn_on) + np.array(self._bias)

    @property
    def white_sigma(self) -> float:
        """Standard deviation of the white noise at the last sample period (sensor's unit)."""
        return self._white_sigma

    def _set_period(self, dt_us: int) -> None:
        dt_s = dt_us * 1e-6
        self._dt_us = dt_us
        self._phi, self._bias_step_sigma = gauss_markov_coefficients(dt_s, self._tau_s, self._bias_sigma)
        self._white_sigma = self._noise_density / math.sqrt(dt_s)

    def corrupt(self, dt_us: int, x: float, y: float, z: float) -> tuple[float, float, float]:
        """The measured vector for the true ``(x, y, z)`` sampled ``dt_us`` after the last one."""
        stream = self._stream
        if stream is None:
            return x, y, z
        if dt_us != self._dt_us:
            self._set_period(dt_us)
        n0, n1, n2, w0, w1, w2 = stream.take(6)
        phi = self._phi
        step = self._bias_step_sigma
        bias = self._bias
        b0 = bias[0] = phi * bias[0] + step * n0
        b1 = bias[1] = phi * bias[1] + step * n1
        b2 = bias[2] = phi * bias[2] + step * n2
        white = self._white_sigma
        turn_on = self._turn_on
        return (
            x + turn_on[0] + b0 + white * w0,
            y + turn_on[1] + b1 + white * w1,
            z + turn_on[2] + b2 + white * w2,
        )
