"""IMU: specific force and body rate in FRD with white noise, Gauss-Markov bias and turn-on bias.

The model is the Gazebo / Kalibr one (PX4-SITL_gazebo-classic gazebo_imu_plugin): per axis,
``measured = true + turn_on + b + noise_density / sqrt(dt) * n`` with b a Gauss-Markov bias
whose driving noise is the "random walk" figure. Figures in ``ImuParams``.
"""

from __future__ import annotations

import numpy as np

from sitl.sensors.noise import NormalStream, Vector3Noise
from sitl.sensors.params import ImuParams


class Imu:
    """Accelerometer (m/s^2, FRD) and gyroscope (rad/s, FRD)."""

    __slots__ = ("_accel", "_gyro")

    def __init__(self, params: ImuParams, stream: NormalStream | None) -> None:
        # Turn-on biases are drawn here in a fixed order: gyroscope, then accelerometer.
        self._gyro = Vector3Noise(
            params.gyro_noise_density,
            params.gyro_bias_random_walk,
            params.gyro_bias_correlation_time_s,
            params.gyro_turn_on_bias_sigma,
            stream,
        )
        self._accel = Vector3Noise(
            params.accel_noise_density,
            params.accel_bias_random_walk,
            params.accel_bias_correlation_time_s,
            params.accel_turn_on_bias_sigma,
            stream,
        )

    @property
    def gyro_bias_rad_s(self) -> np.ndarray:
        """Current gyroscope bias (turn-on + drift), FRD, rad/s."""
        return self._gyro.bias

    @property
    def accel_bias_m_s2(self) -> np.ndarray:
        """Current accelerometer bias (turn-on + drift), FRD, m/s^2."""
        return self._accel.bias

    @property
    def gyro_white_sigma_rad_s(self) -> float:
        """Per-sample white noise standard deviation of the gyroscope at the last period, rad/s."""
        return self._gyro.white_sigma

    @property
    def accel_white_sigma_m_s2(self) -> float:
        """Per-sample white noise standard deviation of the accelerometer at the last period, m/s^2."""
        return self._accel.white_sigma

    def sample(self, dt_us: int, specific_force_frd_m_s2, omega_frd_rad_s) -> tuple[float, ...]:
        """(xacc, yacc, zacc, xgyro, ygyro, zgyro) for true 3-float sequences, ``dt_us`` after the last.

        The true values are the means over the sample period (delta-velocity and delta-angle
        over dt), as the suite passes them.
        """
        fx, fy, fz = specific_force_frd_m_s2
        wx, wy, wz = omega_frd_rad_s
        return self._accel.corrupt(dt_us, fx, fy, fz) + self._gyro.corrupt(dt_us, wx, wy, wz)
