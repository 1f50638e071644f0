"""One aligned IMU sample through both filters in a single compiled call (the estimator's hot path).

The steps are those the estimator made one Python call each for: check the IMU and mag sample,
attitude prediction, gravity fusion on the bias-corrected accelerometer, magnetic heading fusion,
accelerometer to NED, baro queueing, the position filter's step, the GPS-observed tilt handed
back to the attitude, and the kinematic acceleration. One call instead of eight cuts the
interpreter and argument-unboxing overhead that dominated the estimator's per-sample cost.
The estimator keeps the bookkeeping that is not per-sample arithmetic (alignment, the heading
rejection timer, GPS checks and resets) in Python.
"""
from __future__ import annotations

import math

from numba import njit

from autopilot.estimator import attitude_filter as af
from autopilot.estimator import position_filter as pf

BAD_IMU = 1          # result bits
HAVE_MAG = 2         # the mag sample passed its checks (and was stored)
HEADING_FUSED = 4    # the heading fusion accepted it
GPS_DONE = 8         # the pending GPS fix was processed at the horizon

MAG_NONE = 0         # mag_mode: no mag in this sample
MAG_FUSE = 1         # check it and fuse the heading
MAG_CHECK = 2        # check it only (the heading is not aligned yet: the estimator aligns it)


@njit(cache=True)
def imu_step(t_us, dt, accel_in, gyro_in, mag_in, mag_mode, mag_lo, mag_hi, mag_ref, mag_chk, h_rel, baro_t_us,
             accel_range2, gyro_range2, q, bias, P_att, att_cfg, att_status, omega, accel, gyro, mag,
             accel_corr, accel_ned, a_ned_raw, R, x, P, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx, baro_t,
             baro_h, baro_idx, gps_t, gps_meas, gps_var, gps_flags, pcfg, status):
    """Returns a bitmask of BAD_IMU, HAVE_MAG, HEADING_FUSED, GPS_DONE. A bad IMU sample (not
    finite, or beyond the accelerometer / gyro range) changes nothing."""
    ax, ay, az = accel_in[0], accel_in[1], accel_in[2]
    gx, gy, gz = gyro_in[0], gyro_in[1], gyro_in[2]
    if not (math.isfinite(ax + ay + az) and math.isfinite(gx + gy + gz)):
        return BAD_IMU
    if ax * ax + ay * ay + az * az > accel_range2 or gx * gx + gy * gy + gz * gz > gyro_range2:
        return BAD_IMU
    accel[0], accel[1], accel[2] = ax, ay, az
    gyro[0], gyro[1], gyro[2] = gx, gy, gz
    result = 0
    if mag_mode != MAG_NONE:
        mx, my, mz = mag_in[0], mag_in[1], mag_in[2]
        strength = math.sqrt(mx * mx + my * my + mz * mz)
        ok = math.isfinite(strength) and mag_lo <= strength <= mag_hi
        if ok and math.isfinite(mag_ref):
            ok = abs(strength - mag_ref) <= mag_chk
        if ok:
            mag[0], mag[1], mag[2] = mx, my, mz
            result |= HAVE_MAG
    af.attitude_predict(q, bias, P_att, gyro, dt, att_cfg, omega)
    for i in range(3):   # gravity from the bias-corrected accelerometer (the bias is not a tilt too)
        accel_corr[i] = accel[i] - xc[pf.IX_B + i]
    af.fuse_gravity(q, bias, P_att, accel_corr, accel_ned, att_cfg, att_status)
    if mag_mode == MAG_FUSE and result & HAVE_MAG:
        if af.fuse_heading(q, bias, P_att, mag, att_cfg, att_status, False):
            result |= HEADING_FUSED
    af.specific_force_to_ned(q, accel, a_ned_raw)
    if not math.isnan(h_rel):
        pf.push_baro(baro_t_us, h_rel, baro_t, baro_h, baro_idx)
    af.quat_to_dcm(q, R)
    pf.position_step(t_us, a_ned_raw, R, dt, x, P, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx, baro_t, baro_h,
                     baro_idx, gps_t, gps_meas, gps_var, gps_flags, pcfg, status)
    tn, te = status[pf.ST_TILT_N], status[pf.ST_TILT_E]
    if tn != 0.0 or te != 0.0:           # GPS-observed tilt error: hand it to the attitude
        af.rotate_world(q, tn, te, 0.0)
        status[pf.ST_TILT_N] = 0.0
        status[pf.ST_TILT_E] = 0.0
    bn, be, bd = xc[pf.IX_B], xc[pf.IX_B + 1], xc[pf.IX_B + 2]
    for i in range(3):                   # kinematic acceleration: minus the body-frame bias in NED
        accel_ned[i] = a_ned_raw[i] - (R[i, 0] * bn + R[i, 1] * be + R[i, 2] * bd)
    if status[pf.ST_GPS_DONE] != 0.0:
        status[pf.ST_GPS_DONE] = 0.0
        result |= GPS_DONE
    return result
