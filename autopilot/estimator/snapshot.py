"""Packing the estimator state into one flat vector for an Estimate (one compiled call, one copy).

Layout of the vector (indices below): the Estimate's arrays are read-only views into one copy
of it, so a snapshot costs one kernel call, one copy and the dataclass construction.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.estimator.attitude_filter import quat_to_dcm
from autopilot.estimator.local_frame import EARTH_RADIUS_M

V_Q, V_OMEGA, V_POS, V_VEL, V_ACC, V_GBIAS, V_ABIAS, V_POS_STD, V_VEL_STD = 0, 4, 7, 10, 13, 16, 19, 22, 25
V_ROLL, V_PITCH, V_YAW, V_TILT_STD, V_YAW_STD, V_LAT, V_LON = 28, 29, 30, 31, 32, 33, 34
V_SIZE = 35


@njit(cache=True)
def pack_snapshot(q, omega, xc, accel_ned, gyro_bias, P_att, P_pos, origin_lat_deg, origin_lon_deg, out):
    """Fill out[V_SIZE]; V_LAT/V_LON are NaN when origin_lat_deg is NaN."""
    for i in range(4):
        out[V_Q + i] = q[i]
    for i in range(3):
        out[V_OMEGA + i] = omega[i]
        out[V_POS + i] = xc[i]
        out[V_VEL + i] = xc[3 + i]
        out[V_ACC + i] = accel_ned[i]
        out[V_GBIAS + i] = gyro_bias[i]
        out[V_ABIAS + i] = 0.0
        out[V_POS_STD + i] = math.sqrt(max(0.0, P_pos[i, i]))
        out[V_VEL_STD + i] = math.sqrt(max(0.0, P_pos[3 + i, 3 + i]))
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[V_ROLL] = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    out[V_PITCH] = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    out[V_YAW] = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    for i in range(3):      # the filter keeps the accelerometer bias in the body frame: report it in NED
        out[V_ABIAS + i] = R[i, 0] * xc[6] + R[i, 1] * xc[7] + R[i, 2] * xc[8]
    Pw = R @ np.ascontiguousarray(P_att[:3, :3]) @ R.T
    out[V_TILT_STD] = math.sqrt(max(0.0, max(Pw[0, 0], Pw[1, 1])))
    out[V_YAW_STD] = math.sqrt(max(0.0, Pw[2, 2]))
    if math.isnan(origin_lat_deg):
        out[V_LAT] = math.nan
        out[V_LON] = math.nan
    else:
        _reproject(origin_lat_deg, origin_lon_deg, xc[0], xc[1], out)


@njit(cache=True)
def reproject_into(lat0_deg, lon0_deg, north_m, east_m, out):
    """out[V_LAT], out[V_LON] of a local north/east offset from the origin (lat0, lon0 in deg)."""
    _reproject(lat0_deg, lon0_deg, north_m, east_m, out)


@njit(cache=True)
def _reproject(lat0_deg, lon0_deg, north_m, east_m, out):
    """Inverse azimuthal equidistant projection (as local_frame.local_to_geodetic)."""
    x = north_m / EARTH_RADIUS_M
    y = east_m / EARTH_RADIUS_M
    c = math.sqrt(x * x + y * y)
    if c == 0.0:
        out[V_LAT] = lat0_deg
        out[V_LON] = lon0_deg
        return
    lat0 = math.radians(lat0_deg)
    sin_c, cos_c = math.sin(c), math.cos(c)
    lat = math.asin(max(-1.0, min(1.0, cos_c * math.sin(lat0) + x * sin_c * math.cos(lat0) / c)))
    d_lon = math.atan2(y * sin_c, c * math.cos(lat0) * cos_c - x * math.sin(lat0) * sin_c)
    lon = lon0_deg + math.degrees(d_lon)
    if lon >= 180.0 or lon < -180.0:
        lon = (lon + 180.0) % 360.0 - 180.0
    out[V_LAT] = math.degrees(lat)
    out[V_LON] = lon
