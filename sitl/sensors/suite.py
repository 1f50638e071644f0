"""SensorSuite: every sensor of one vehicle, seeded, sampled from the dynamics' truth.

The lockstep loop calls ``sample_hil_sensor`` and ``sample_gps`` once per sensor step (250 Hz)
with the same integer time stamp. The noise period of each sample is the difference of
successive time stamps. ``noise=False`` gives exact readings (the truth, converted).
"""

from __future__ import annotations

import math
import operator

from sitl.geo import DEFAULT_HOME, GeoPoint
from sitl.sensors.barometer import Barometer, check_isa_output
from sitl.sensors.gps import Gps
from sitl.sensors.imu import Imu
from sitl.sensors.magnetometer import Magnetometer
from sitl.sensors.noise import (
    STREAM_BAROMETER,
    STREAM_GPS,
    STREAM_IMU,
    STREAM_MAGNETOMETER,
    NormalStream,
    sensor_generator,
    validate_seed,
)
from sitl.sensors.params import SensorParams
from sitl.sensors.samples import (
    HIL_SENSOR_FIELDS_UPDATED,
    HIL_SENSOR_UPDATED_RESET,
    GpsSample,
    HilSensorSample,
)

_make_hil_sensor = HilSensorSample._make


def _time_us(t_us) -> int:
    if isinstance(t_us, bool):
        raise ValueError(f"t_us must be an integer count of microseconds, got {t_us!r}")
    try:
        return operator.index(t_us)
    except TypeError:
        raise ValueError(f"t_us must be an integer count of microseconds, got {t_us!r}") from None


def _floats(values, count: int, name: str) -> list[float]:
    """``values`` (numpy array or sequence) as ``count`` Python floats, or ValueError."""
    try:
        out = values.tolist()
    except AttributeError:
        out = list(values)
    if len(out) != count:
        raise ValueError(f"truth.{name} must have {count} values, got {values!r}")
    return out


def _all_finite(a, b, c, d) -> bool:
    """True if every value of the four lists is a finite number; False for NaN, inf or a
    non-number (the sum of all is finite exactly then, short of an overflow to inf)."""
    try:
        return math.isfinite(sum(a) + sum(b) + sum(c) + sum(d))
    except TypeError:
        return False


class SensorSuite:
    """IMU, magnetometer, barometer and GPS of one vehicle.

    ``seed`` fixes every noise sequence: each sensor draws from its own stream derived from it.
    """

    def __init__(self, home: GeoPoint = DEFAULT_HOME, seed: int = 0, noise: bool = True,
                 params: SensorParams | None = None) -> None:
        if not isinstance(home, GeoPoint):
            raise ValueError(f"home must be a GeoPoint, got {home!r}")
        if not isinstance(noise, bool):
            raise ValueError(f"noise must be True or False, got {noise!r}")
        params = SensorParams() if params is None else params
        if not isinstance(params, SensorParams):
            raise ValueError(f"params must be a SensorParams, got {params!r}")
        seed = validate_seed(seed)
        # The physics helper owns the atmosphere and the Earth field; imported here so that
        # importing sitl.sensors alone never needs them.
        from sitl.environment import GRAVITY_M_S2, isa, magnetic_field_ned_gauss

        check_isa_output(isa, home.alt_m)

        def stream(number: int) -> NormalStream | None:
            return NormalStream(sensor_generator(seed, number)) if noise else None

        self._home = home
        self._seed = seed
        self._noise = noise
        self._params = params
        self._imu = Imu(params.imu, stream(STREAM_IMU))
        self._magnetometer = Magnetometer(
            params.magnetometer, magnetic_field_ned_gauss(home.lat_deg, home.lon_deg, home.alt_m),
            stream(STREAM_MAGNETOMETER),
        )
        self._barometer = Barometer(params.barometer, home.alt_m, isa, GRAVITY_M_S2, stream(STREAM_BAROMETER))
        self._gps = Gps(params.gps, home, stream(STREAM_GPS))
        self._last_t_us: int | None = None
        self._reset_pending = False

    @property
    def home(self) -> GeoPoint:
        return self._home

    @property
    def seed(self) -> int:
        return self._seed

    @property
    def noise(self) -> bool:
        return self._noise

    @property
    def params(self) -> SensorParams:
        return self._params

    @property
    def imu(self) -> Imu:
        return self._imu

    @property
    def magnetometer(self) -> Magnetometer:
        return self._magnetometer

    @property
    def barometer(self) -> Barometer:
        return self._barometer

    @property
    def gps(self) -> Gps:
        return self._gps

    def reset(self) -> None:
        """The simulation was reset: sim time may restart, and the next HIL_SENSOR carries bit 31.

        Noise streams and biases continue (same hardware); time bookkeeping and the GPS history
        start afresh.
        """
        self._last_t_us = None
        self._reset_pending = True
        self._gps.reset()

    def sample_hil_sensor(self, t_us: int, truth) -> HilSensorSample:
        """IMU, magnetometer and barometer at ``t_us`` for ``truth`` (a sitl.dynamics.Truth).

        The IMU reports the truth's means over the last physics call (delta-velocity / dt and
        delta-angle / dt, as a real IMU integrates between samples); the magnetometer and the
        barometer the attitude and height at ``t_us``.
        """
        t = _time_us(t_us)
        last = self._last_t_us
        if last is None:
            dt_us = self._params.nominal_sensor_period_us
        else:
            dt_us = t - last
            if dt_us <= 0:
                raise ValueError(f"HIL_SENSOR time must increase: t_us {t} after {last}")
        force = _floats(truth.mean_specific_force_frd_m_s2, 3, "mean_specific_force_frd_m_s2")
        omega = _floats(truth.mean_omega_frd_rad_s, 3, "mean_omega_frd_rad_s")
        q = _floats(truth.q_ned_frd, 4, "q_ned_frd")
        down_m = _floats(truth.pos_ned_m, 3, "pos_ned_m")[2]
        if not _all_finite(force, omega, q, (down_m,)):
            raise ValueError(
                f"truth has non-finite or non-numeric values at t_us {t}: specific force {force}, omega {omega}, q {q}, down {down_m}"
            )
        if q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] < 1e-12:
            raise ValueError(f"truth.q_ned_frd is not a rotation (zero norm) at t_us {t}: {q}")
        imu = self._imu.sample(dt_us, force, omega)
        mag = self._magnetometer.sample(dt_us, q)
        baro = self._barometer.sample(dt_us, down_m)
        flags = HIL_SENSOR_FIELDS_UPDATED
        if self._reset_pending:
            flags |= HIL_SENSOR_UPDATED_RESET
            self._reset_pending = False
        self._last_t_us = t
        return _make_hil_sensor((t, *imu, *mag, *baro, flags))

    def sample_gps(self, t_us: int, truth) -> GpsSample | None:
        """Record ``truth`` at ``t_us``; a GpsSample when a fix boundary was reached, else None."""
        t = _time_us(t_us)
        pos = _floats(truth.pos_ned_m, 3, "pos_ned_m")
        vel = _floats(truth.vel_ned_m_s, 3, "vel_ned_m_s")
        if not _all_finite(pos, vel, (), ()):
            raise ValueError(f"truth has non-finite or non-numeric position or velocity at t_us {t}: {pos}, {vel}")
        return self._gps.record(t, pos, vel)
