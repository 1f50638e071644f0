"""Packing the estimator state into one flat vector for an Estimate (one compiled call, one copy).

Layout of the vector (layout.py, V_*): the Estimate's arrays are read-only views into one copy
of it, so a snapshot costs one kernel call, one copy and the dataclass construction.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.estimator.attitude_filter import quat_to_dcm
from autopilot.estimator.estimate import Estimate
from autopilot.estimator.layout import (ACCEL_BIAS_FRD_M_S2, ATT_GYRO_BIAS_FRD_RAD_S, NAV_ACCEL_NED_M_S2,
                                        NAV_OMEGA_FRD_RAD_S, NAV_POS_NED_M, NAV_Q_NED_FRD, NAV_VEL_NED_M_S, POS_NED_M,
                                        V_ACCEL_BIAS_NED_M_S2, V_ACCEL_NED_M_S2, V_GYRO_BIAS_FRD_RAD_S, V_LAT_DEG,
                                        V_LON_DEG, V_OMEGA_FRD_RAD_S, V_PITCH_RAD, V_POS_NED_M, V_POS_STD_NED_M,
                                        V_Q_NED_FRD, V_ROLL_RAD, V_TILT_STD_RAD, V_VEL_NED_M_S, V_VEL_STD_NED_M_S,
                                        V_YAW_RAD, V_YAW_STD_RAD, VEL_NED_M_S)
from contract.physical_constants import EARTH_RADIUS_M


@njit(cache=True)
def pack_snapshot(nav, att_state, att_cov, pos_now, pos_cov, origin_lat_deg, origin_lon_deg, out):
    """Fill out[N_SNAPSHOT] from the estimate (nav), the attitude state and covariance, the
    current-time position state and the position covariance (layout.py); V_LAT_DEG/V_LON_DEG are
    NaN when origin_lat_deg is NaN."""
    q = nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4]
    for i in range(4):
        out[V_Q_NED_FRD + i] = q[i]
    for i in range(3):
        out[V_OMEGA_FRD_RAD_S + i] = nav[NAV_OMEGA_FRD_RAD_S + i]
        out[V_POS_NED_M + i] = nav[NAV_POS_NED_M + i]
        out[V_VEL_NED_M_S + i] = nav[NAV_VEL_NED_M_S + i]
        out[V_ACCEL_NED_M_S2 + i] = nav[NAV_ACCEL_NED_M_S2 + i]
        out[V_GYRO_BIAS_FRD_RAD_S + i] = att_state[ATT_GYRO_BIAS_FRD_RAD_S + i]
        out[V_ACCEL_BIAS_NED_M_S2 + i] = 0.0
        out[V_POS_STD_NED_M + i] = math.sqrt(max(0.0, pos_cov[POS_NED_M + i, POS_NED_M + i]))
        out[V_VEL_STD_NED_M_S + i] = math.sqrt(max(0.0, pos_cov[VEL_NED_M_S + i, VEL_NED_M_S + i]))
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[V_ROLL_RAD] = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    out[V_PITCH_RAD] = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    out[V_YAW_RAD] = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    b = ACCEL_BIAS_FRD_M_S2
    for i in range(3):      # the filter keeps the accelerometer bias in the body frame: report it in NED
        out[V_ACCEL_BIAS_NED_M_S2 + i] = R[i, 0] * pos_now[b] + R[i, 1] * pos_now[b + 1] + R[i, 2] * pos_now[b + 2]
    Pw = R @ np.ascontiguousarray(att_cov[:3, :3]) @ R.T
    out[V_TILT_STD_RAD] = math.sqrt(max(0.0, max(Pw[0, 0], Pw[1, 1])))
    out[V_YAW_STD_RAD] = math.sqrt(max(0.0, Pw[2, 2]))
    if math.isnan(origin_lat_deg):
        out[V_LAT_DEG] = math.nan
        out[V_LON_DEG] = math.nan
    else:
        _reproject(origin_lat_deg, origin_lon_deg, pos_now[POS_NED_M], pos_now[POS_NED_M + 1], out)


@njit(cache=True)
def reproject_into(lat0_deg, lon0_deg, north_m, east_m, out):
    """out[V_LAT_DEG], out[V_LON_DEG] of a local north/east offset from the origin (lat0, lon0 in deg)."""
    _reproject(lat0_deg, lon0_deg, north_m, east_m, out)


@njit(cache=True)
def _reproject(lat0_deg, lon0_deg, north_m, east_m, out):
    """Inverse azimuthal equidistant projection (as local_frame.local_to_geodetic)."""
    x = north_m / EARTH_RADIUS_M
    y = east_m / EARTH_RADIUS_M
    c = math.sqrt(x * x + y * y)
    if c == 0.0:
        out[V_LAT_DEG] = lat0_deg
        out[V_LON_DEG] = lon0_deg
        return
    lat0 = math.radians(lat0_deg)
    sin_c, cos_c = math.sin(c), math.cos(c)
    lat = math.asin(max(-1.0, min(1.0, cos_c * math.sin(lat0) + x * sin_c * math.cos(lat0) / c)))
    d_lon = math.atan2(y * sin_c, c * math.cos(lat0) * cos_c - x * math.sin(lat0) * sin_c)
    lon = lon0_deg + math.degrees(d_lon)
    if lon >= 180.0 or lon < -180.0:
        lon = (lon + 180.0) % 360.0 - 180.0
    out[V_LAT_DEG] = math.degrees(lat)
    out[V_LON_DEG] = lon


def estimate_from_snapshot(v: np.ndarray, t_us: int, origin, alt_m: float, baro_offset_m: float, flags,
                           ratios) -> Estimate:
    """The Estimate whose arrays are read-only views of v (a private copy of the packed snapshot)."""
    v.flags.writeable = False
    return Estimate(
        t_us=t_us, q_ned_frd=v[V_Q_NED_FRD:V_Q_NED_FRD + 4], roll_rad=float(v[V_ROLL_RAD]),
        pitch_rad=float(v[V_PITCH_RAD]), yaw_rad=float(v[V_YAW_RAD]),
        omega_frd_rad_s=v[V_OMEGA_FRD_RAD_S:V_OMEGA_FRD_RAD_S + 3], pos_ned_m=v[V_POS_NED_M:V_POS_NED_M + 3],
        vel_ned_m_s=v[V_VEL_NED_M_S:V_VEL_NED_M_S + 3], accel_ned_m_s2=v[V_ACCEL_NED_M_S2:V_ACCEL_NED_M_S2 + 3],
        lat_deg=float(v[V_LAT_DEG]), lon_deg=float(v[V_LON_DEG]), alt_m=float(alt_m), origin=origin,
        gyro_bias_frd_rad_s=v[V_GYRO_BIAS_FRD_RAD_S:V_GYRO_BIAS_FRD_RAD_S + 3],
        accel_bias_ned_m_s2=v[V_ACCEL_BIAS_NED_M_S2:V_ACCEL_BIAS_NED_M_S2 + 3], baro_offset_m=float(baro_offset_m),
        pos_std_ned_m=v[V_POS_STD_NED_M:V_POS_STD_NED_M + 3],
        vel_std_ned_m_s=v[V_VEL_STD_NED_M_S:V_VEL_STD_NED_M_S + 3],
        tilt_std_rad=float(v[V_TILT_STD_RAD]), yaw_std_rad=float(v[V_YAW_STD_RAD]), flags=flags, test_ratios=ratios)
