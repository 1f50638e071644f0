"""Sensor model parameters: one frozen dataclass per sensor, each figure with unit and source.

Sources (checked against the code they name):
- PX4-SITL_gazebo-classic ``models/iris/iris.sdf`` IMU plugin block, which equals the
  ``gazebo_imu_plugin.h`` ADIS16448 defaults (gyro noise density 2*35/3600 deg/s/sqrt(Hz),
  random walk 2*4/3600 deg/s^2/sqrt(Hz), ...).
- PX4-SITL_gazebo-classic / PX4-gazebo-models ``gazebo_magnetometer_plugin.h`` defaults.
- PX4 ``sensor_baro_sim`` and the Gazebo barometer plugin: 1 Pa RMS pressure noise.
- PX4 ``SensorGpsSim.cpp`` / ``GZBridge::addGpsNoise`` (the default receiver's errors, eph, epv),
  PX4's earlier ``SensorGpsSim`` (the standalone receiver's white errors) and the Gazebo GPS
  plugin (delay, the standalone receiver's correlation time).
Figures marked "project choice" have no upstream value; the reason is given next to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from contract.hil_timing import SENSOR_PERIOD_US


def _check_fields(instance, positive: tuple[str, ...] = ()) -> None:
    """Every float field finite and >= 0; the ones named in ``positive`` > 0."""
    for item in fields(instance):
        value = getattr(instance, item.name)
        if isinstance(value, tuple):
            values = value
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            values = (value,)
        else:
            continue
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"{type(instance).__name__}.{item.name} must be finite and >= 0, got {value!r}")
            if item.name in positive and v <= 0:
                raise ValueError(f"{type(instance).__name__}.{item.name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class ImuParams:
    """Gyroscope and accelerometer noise (PX4-SITL_gazebo-classic iris.sdf IMU plugin)."""

    gyro_noise_density: float = 3.394e-4  # rad/s/sqrt(Hz); iris.sdf gyroscopeNoiseDensity
    gyro_bias_random_walk: float = 3.8785e-5  # rad/s^2/sqrt(Hz); iris.sdf gyroscopeRandomWalk
    gyro_bias_correlation_time_s: float = 1000.0  # iris.sdf gyroscopeBiasCorrelationTime
    gyro_turn_on_bias_sigma: float = 0.0087  # rad/s; iris.sdf gyroscopeTurnOnBiasSigma (0.5 deg/s)
    accel_noise_density: float = 0.004  # m/s^2/sqrt(Hz); iris.sdf accelerometerNoiseDensity
    accel_bias_random_walk: float = 0.006  # m/s^3/sqrt(Hz); iris.sdf accelerometerRandomWalk
    accel_bias_correlation_time_s: float = 300.0  # iris.sdf accelerometerBiasCorrelationTime
    accel_turn_on_bias_sigma: float = 0.196  # m/s^2; iris.sdf accelerometerTurnOnBiasSigma (20 mg)

    def __post_init__(self) -> None:
        _check_fields(self, positive=("gyro_bias_correlation_time_s", "accel_bias_correlation_time_s"))


@dataclass(frozen=True)
class MagnetometerParams:
    """Magnetometer noise (gazebo_magnetometer_plugin.h defaults, ADIS16448 figures)."""

    noise_density: float = 4.0e-4  # gauss/sqrt(Hz); kDefaultNoiseDensity
    bias_random_walk: float = 6.4e-6  # gauss/s/sqrt(Hz); kDefaultRandomWalk
    bias_correlation_time_s: float = 600.0  # kDefaultBiasCorrelationTime

    def __post_init__(self) -> None:
        _check_fields(self, positive=("bias_correlation_time_s",))


@dataclass(frozen=True)
class BarometerParams:
    """Barometer pressure error: white noise plus a slow Gauss-Markov drift."""

    white_noise_pa: float = 1.0  # Pa RMS; PX4 sensor_baro_sim and Gazebo barometer plugin ("1 Pa RMS noise")
    # Project choice: upstream sims only offer a linear drift that defaults to zero. A wandering
    # offset of 2 Pa (about 0.17 m of altitude at home) over minutes gives the estimator a
    # baro/GPS height disagreement to handle while staying near upstream's drift-free default;
    # 5 Pa (0.4 m) made the truth altitude wander 0.2 m RMS within one 40 s flight, more than the
    # vertical hover bound the flight tests hold the controller to.
    drift_sigma_pa: float = 2.0  # Pa, steady-state standard deviation
    drift_correlation_time_s: float = 300.0  # s

    def __post_init__(self) -> None:
        _check_fields(self, positive=("drift_correlation_time_s",))


@dataclass(frozen=True)
class GpsParams:
    """GPS receiver: rate, latency, position and velocity errors, reported quality.

    The defaults are PX4's own simulated receiver (the ``px4`` profile of ``GPS_PROFILES``):
    ``SensorGpsSim.cpp`` (SIH) and ``GZBridge::addGpsNoise`` (Gazebo), "based on ublox F9P".
    Per axis PX4 steps, at 8 Hz, ``x[k+1] = 0.76 x[k] + 0.02 * 0.8 * n`` for the position error and
    ``v[k+1] = 0.54 v[k] + 0.4 * 0.05 * n`` for the velocity error (vertical 1.5x and 1.2x); as
    continuous Gauss-Markov processes: tau = -0.125 s / ln(phi), sigma = step / sqrt(1 - phi^2).
    """

    period_us: int = 100_000  # 10 Hz fixes on the 100 ms boundaries of sim time; project choice
    latency_us: int = 120_000  # PX4-SITL_gazebo-classic gazebo_gps_plugin gps_delay_ (120 ms)
    # Position error per NED axis: a Gauss-Markov process plus white noise.
    position_correlation_time_s: float = 0.456  # s; PX4 SensorGpsSim: -0.125 s / ln 0.76
    horizontal_drift_sigma_m: float = 0.0246  # m per axis; PX4 SensorGpsSim: 0.016 / sqrt(1 - 0.76^2)
    vertical_drift_sigma_m: float = 0.0369  # m; PX4 SensorGpsSim: 1.5x horizontal
    horizontal_white_sigma_m: float = 0.0  # m per axis; PX4's receiver has no white part
    vertical_white_sigma_m: float = 0.0  # m
    # Velocity error per NED axis: Gauss-Markov, white noise when the correlation time is 0.
    velocity_correlation_time_s: float = 0.203  # s; PX4 SensorGpsSim: -0.125 s / ln 0.54
    velocity_sigma_ned_m_s: tuple[float, float, float] = (0.0238, 0.0238, 0.0285)  # PX4: 0.02 / sqrt(1 - 0.54^2); down 1.2x
    eph_m: float = 0.9  # reported horizontal accuracy; PX4 SensorGpsSim (3D fix)
    epv_m: float = 1.78  # reported vertical accuracy; PX4 SensorGpsSim (3D fix)
    fix_type: int = 3  # GPS_FIX_TYPE_3D_FIX (MAVLink common.xml)
    satellites_visible: int = 10  # PX4 SIM_GPS_USED

    def __post_init__(self) -> None:
        for name in ("period_us", "latency_us", "fix_type", "satellites_visible"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"GpsParams.{name} must be a non-negative int, got {value!r}")
        if self.period_us == 0:
            raise ValueError("GpsParams.period_us must be > 0")
        if len(self.velocity_sigma_ned_m_s) != 3:
            raise ValueError(
                f"GpsParams.velocity_sigma_ned_m_s must have 3 values, got {self.velocity_sigma_ned_m_s!r}"
            )
        _check_fields(self, positive=("position_correlation_time_s",))


# A single-frequency receiver without corrections (an M8N-class module), the harder case: PX4's
# SensorGpsSim before its F9P model, white errors (0.2 m, 0.5 m; velocity 0.06, 0.077, 0.158 m/s) plus a slow
# wander (multipath, atmosphere) of 0.3 m per horizontal axis with the Gazebo GPS plugin's 60 s
# correlation time (gazebo_gps_plugin gps_corellation_time_); the 0.3 m and the vertical 1.5x are
# project choices that keep the total 1-sigma error below the reported eph / epv.
STANDALONE_GPS = GpsParams(
    position_correlation_time_s=60.0,
    horizontal_drift_sigma_m=0.3,
    vertical_drift_sigma_m=0.45,
    horizontal_white_sigma_m=0.2,
    vertical_white_sigma_m=0.5,
    velocity_correlation_time_s=0.0,
    velocity_sigma_ned_m_s=(0.06, 0.077, 0.158),
)

# `sitl run --gps-profile NAME`: the receiver models by name; "px4" is the default.
GPS_PROFILES: dict[str, GpsParams] = {"px4": GpsParams(), "standalone": STANDALONE_GPS}


@dataclass(frozen=True)
class SensorParams:
    """All sensor parameters; the defaults are the figures above."""

    imu: ImuParams = field(default_factory=ImuParams)
    magnetometer: MagnetometerParams = field(default_factory=MagnetometerParams)
    barometer: BarometerParams = field(default_factory=BarometerParams)
    gps: GpsParams = field(default_factory=GpsParams)
    # Period assumed for the noise of the very first HIL_SENSOR sample, before two time stamps
    # exist: 250 Hz, the rate the lockstep loop samples the sensors at.
    nominal_sensor_period_us: int = SENSOR_PERIOD_US

    def __post_init__(self) -> None:
        for name, kind in (("imu", ImuParams), ("magnetometer", MagnetometerParams),
                           ("barometer", BarometerParams), ("gps", GpsParams)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"SensorParams.{name} must be a {kind.__name__}, got {getattr(self, name)!r}")
        period = self.nominal_sensor_period_us
        if isinstance(period, bool) or not isinstance(period, int) or period <= 0:
            raise ValueError(f"SensorParams.nominal_sensor_period_us must be a positive int, got {period!r}")
