"""The estimator's output: a snapshot of the vehicle state with health flags.

FlightCore.estimate builds one (at most once per on_sensor call) from the filter arrays; the
arrays in it are read-only views of a private copy, so holding an Estimate never sees later
updates (copy an array before modifying it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autopilot.estimator.local_frame import LocalOrigin


@dataclass(frozen=True, slots=True)
class EstimatorFlags:
    """Health and convergence; the arming checks and mode checks read these."""

    gyro_ok: bool       # gyro samples arriving, finite, within the sensor range
    accel_ok: bool      # accel samples arriving, finite, within the sensor range
    mag_ok: bool        # mag fused within the last 1 s, field strength plausible, innovation within gate
    baro_ok: bool       # baro fused within the last 1 s, innovation within gate
    gps_ok: bool        # 3D fix, eph/epv/satellites within EKF2_REQ_* for EKF2_REQ_GPS_H seconds
    attitude_ok: bool   # tilt aligned (tilt std below 0.05 rad) and heading aligned by the mag
    velocity_ok: bool   # horizontal and vertical velocity aided (GPS velocity fused recently)
    position_xy_ok: bool  # GPS position or velocity fused within EKF2_NOAID_TOUT (PX4 dead-reckoning limit)
    position_z_ok: bool   # height aided by baro or GPS
    position_ok: bool   # position_xy_ok and position_z_ok
    converged: bool     # all of the above and the covariances below their thresholds


@dataclass(frozen=True, slots=True)
class TestRatios:
    """Innovation test ratios, innovation^2 / (gate^2 * innovation variance); < 1 passes (PX4 estimator_status)."""

    mag_heading: float
    gps_vel: float      # max over the three axes
    gps_pos: float      # max over north/east
    gps_hgt: float
    baro_hgt: float


@dataclass(frozen=True, slots=True)
class Estimate:
    t_us: int                     # time of the last IMU sample fused
    q_ned_frd: np.ndarray         # (4,) [w, x, y, z], body FRD -> NED
    roll_rad: float
    pitch_rad: float
    yaw_rad: float                # from north, NED
    omega_frd_rad_s: np.ndarray   # (3,) bias-corrected, low-passed body rates
    pos_ned_m: np.ndarray         # (3,) from the local origin
    vel_ned_m_s: np.ndarray       # (3,)
    accel_ned_m_s2: np.ndarray    # (3,) kinematic acceleration (gravity removed, bias corrected)
    lat_deg: float                # NaN until the origin is set
    lon_deg: float                # NaN until the origin is set
    alt_m: float                  # AMSL; NaN until the height reference is set
    origin: LocalOrigin | None    # set at the first good GPS fix
    gyro_bias_frd_rad_s: np.ndarray   # (3,)
    accel_bias_ned_m_s2: np.ndarray   # (3,) as learned by the velocity filter
    baro_offset_m: float          # baro altitude minus GPS altitude as estimated (0 before GPS)
    pos_std_ned_m: np.ndarray     # (3,) 1-sigma
    vel_std_ned_m_s: np.ndarray   # (3,) 1-sigma
    tilt_std_rad: float           # 1-sigma
    yaw_std_rad: float            # 1-sigma
    flags: EstimatorFlags
    test_ratios: TestRatios
