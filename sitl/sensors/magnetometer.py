"""Magnetometer: the home field rotated into FRD, plus white noise and a Gauss-Markov bias.

``m_frd = R(q_ned_frd)^T m_ned``, with m_ned the Earth field at home (sitl.environment), in
gauss. Noise figures from the Gazebo magnetometer plugin (``MagnetometerParams``).
"""

from __future__ import annotations

import numpy as np

from sitl.sensors.noise import NormalStream, Vector3Noise
from sitl.sensors.params import MagnetometerParams


def rotate_ned_to_frd(q_wxyz, vector_ned) -> tuple[float, float, float]:
    """R(q)^T v: a NED vector expressed in the body (FRD) frame, q = q_ned_frd [w, x, y, z].

    The quaternion need not be exactly unit: the rotation is normalised by |q|^2.
    """
    w, x, y, z = q_wxyz
    vn, ve, vd = vector_ned
    s = 2.0 / (w * w + x * x + y * y + z * z)
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz = s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    # columns of R (body -> NED) dotted with v
    return (
        (1.0 - yy - zz) * vn + (xy + wz) * ve + (xz - wy) * vd,
        (xy - wz) * vn + (1.0 - xx - zz) * ve + (yz + wx) * vd,
        (xz + wy) * vn + (yz - wx) * ve + (1.0 - xx - yy) * vd,
    )


class Magnetometer:
    """Three-axis magnetometer in gauss, FRD."""

    __slots__ = ("_field_ned_gauss", "_noise")

    def __init__(self, params: MagnetometerParams, field_ned_gauss, stream: NormalStream | None) -> None:
        field = np.asarray(field_ned_gauss, dtype=float)
        if field.shape != (3,) or not np.all(np.isfinite(field)):
            raise ValueError(f"magnetic field must be 3 finite values (gauss, NED), got {field_ned_gauss!r}")
        self._field_ned_gauss = tuple(field.tolist())
        self._noise = Vector3Noise(
            params.noise_density,
            params.bias_random_walk,
            params.bias_correlation_time_s,
            0.0,  # no turn-on bias: the upstream model has none
            stream,
        )

    @property
    def field_ned_gauss(self) -> np.ndarray:
        """The Earth field the sensor sees, NED, gauss."""
        return np.array(self._field_ned_gauss)

    @property
    def bias_gauss(self) -> np.ndarray:
        """Current bias, FRD, gauss."""
        return self._noise.bias

    @property
    def white_sigma_gauss(self) -> float:
        """Per-sample white noise standard deviation at the last period, gauss."""
        return self._noise.white_sigma

    def sample(self, dt_us: int, q_ned_frd) -> tuple[float, float, float]:
        """(xmag, ymag, zmag) in gauss for attitude ``q_ned_frd`` [w, x, y, z]."""
        mx, my, mz = rotate_ned_to_frd(q_ned_frd, self._field_ned_gauss)
        return self._noise.corrupt(dt_us, mx, my, mz)
