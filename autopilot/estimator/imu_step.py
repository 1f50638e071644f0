"""One aligned IMU sample through both filters in a single compiled call (the estimator's hot path).

The steps are those the estimator made one Python call each for: check the IMU and mag sample,
attitude prediction, gravity fusion on the bias-corrected accelerometer (only while GPS velocity
does not observe the tilt: gps_tilt_aided), magnetic heading fusion, accelerometer to NED, baro
queueing, the position filter's step, the GPS-observed tilt handed back to the attitude, and the
kinematic acceleration. One call instead of eight cuts the
interpreter and argument-unboxing overhead that dominated the estimator's per-sample cost.
The estimator keeps the bookkeeping that is not per-sample arithmetic (alignment, the heading
rejection timer, GPS checks and resets) in Python.
"""
from __future__ import annotations

import math

from numba import njit

import numpy as np
from autopilot.estimator import attitude_filter as af
from autopilot.estimator import position_filter as pf
from autopilot.estimator.layout import (ACCEL_BIAS_FRD_M_S2, ATT_Q_NED_FRD, IN_ACCEL_FRD_M_S2, IN_BARO_HGT_M,
                                        IN_BARO_T_US, IN_DT_S, IN_GYRO_FRD_RAD_S, IN_MAG_FRD_GAUSS, IN_MAG_MODE,
                                        IN_T_US, K_ACCEL_RANGE2_M2_S4, K_GYRO_RANGE2_RAD2_S2, K_MAG_MAX_GAUSS,
                                        K_MAG_MIN_GAUSS, K_MAG_REF_GAUSS, K_MAG_TOL_GAUSS, K_XY_AIDED,
                                        NAV_ACCEL_NED_M_S2, NAV_OMEGA_FRD_RAD_S, NAV_POS_NED_M, NAV_Q_NED_FRD,
                                        NAV_VEL_NED_M_S, POS_NED_M, ROW_NOW, SMP_ACCEL_FRD_M_S2, SMP_GYRO_FRD_RAD_S,
                                        SMP_MAG_FRD_GAUSS, ST_GPS_DONE, ST_T_HORIZON_US, ST_T_VEL_FUSED_US,
                                        ST_TILT_CORR_E_RAD, ST_TILT_CORR_N_RAD, TILT_ERR_NE_RAD, VEL_NED_M_S)

BAD_IMU = 1          # result bits
HAVE_MAG = 2         # the mag sample passed its checks (and was stored)
HEADING_FUSED = 4    # the heading fusion accepted it
GPS_DONE = 8         # the pending GPS fix was processed at the horizon

MAG_NONE = 0         # inputs[IN_MAG_MODE]: no mag in this sample
MAG_FUSE = 1         # check it and fuse the heading
MAG_CHECK = 2        # check it only (the heading is not aligned yet: the estimator aligns it)
# GPS velocity observes the tilt while it was fused at the horizon within this long; after that the
# gravity fusion takes the tilt back. Project choice: the estimator's 1 s "recent" window for a
# sensor (estimator.py SENSOR_TIMEOUT_US); PX4 stops GNSS aiding after a longer data gap, but there
# the gyro bias is in the same filter as the velocity.
GPS_TILT_AID_TIMEOUT_US = 1_000_000


@njit(cache=True)
def gps_tilt_aided(params, status):
    """True while the GPS velocity corrects the tilt (through the position filter's tilt error):
    horizontal aiding has started and a GPS velocity was fused within GPS_TILT_AID_TIMEOUT_US of
    the delayed horizon."""
    return params[K_XY_AIDED] > 0.5 and \
        status[ST_T_HORIZON_US] - status[ST_T_VEL_FUSED_US] <= GPS_TILT_AID_TIMEOUT_US


@njit(cache=True)
def imu_step(inputs, params, att_state, att_cov, sample, nav, status, pos_state, pos_cov, imu_ring, baro_ring, gps,
             ring_index):
    """One sample (inputs, layout IN_*) through both filters; the arrays are laid out as
    estimator/layout.py says. Returns a bitmask of BAD_IMU, HAVE_MAG, HEADING_FUSED, GPS_DONE.
    A bad IMU sample (not finite, or beyond the accelerometer / gyro range) changes nothing."""
    ax, ay, az = inputs[IN_ACCEL_FRD_M_S2], inputs[IN_ACCEL_FRD_M_S2 + 1], inputs[IN_ACCEL_FRD_M_S2 + 2]
    gx, gy, gz = inputs[IN_GYRO_FRD_RAD_S], inputs[IN_GYRO_FRD_RAD_S + 1], inputs[IN_GYRO_FRD_RAD_S + 2]
    if not (math.isfinite(ax + ay + az) and math.isfinite(gx + gy + gz)):
        return BAD_IMU
    if ax * ax + ay * ay + az * az > params[K_ACCEL_RANGE2_M2_S4] \
            or gx * gx + gy * gy + gz * gz > params[K_GYRO_RANGE2_RAD2_S2]:
        return BAD_IMU
    accel = sample[SMP_ACCEL_FRD_M_S2:SMP_ACCEL_FRD_M_S2 + 3]
    gyro = sample[SMP_GYRO_FRD_RAD_S:SMP_GYRO_FRD_RAD_S + 3]
    mag = sample[SMP_MAG_FRD_GAUSS:SMP_MAG_FRD_GAUSS + 3]
    accel[0], accel[1], accel[2] = ax, ay, az
    gyro[0], gyro[1], gyro[2] = gx, gy, gz
    t_us = int(inputs[IN_T_US])
    dt = inputs[IN_DT_S]
    mag_mode = int(inputs[IN_MAG_MODE])
    result = 0
    if mag_mode != MAG_NONE:
        mx, my, mz = inputs[IN_MAG_FRD_GAUSS], inputs[IN_MAG_FRD_GAUSS + 1], inputs[IN_MAG_FRD_GAUSS + 2]
        strength = math.sqrt(mx * mx + my * my + mz * mz)
        ok = math.isfinite(strength) and params[K_MAG_MIN_GAUSS] <= strength <= params[K_MAG_MAX_GAUSS]
        if ok and math.isfinite(params[K_MAG_REF_GAUSS]):
            ok = abs(strength - params[K_MAG_REF_GAUSS]) <= params[K_MAG_TOL_GAUSS]
        if ok:
            mag[0], mag[1], mag[2] = mx, my, mz
            result |= HAVE_MAG
    q = att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4]
    omega = nav[NAV_OMEGA_FRD_RAD_S:NAV_OMEGA_FRD_RAD_S + 3]
    accel_ned = nav[NAV_ACCEL_NED_M_S2:NAV_ACCEL_NED_M_S2 + 3]
    x_now = pos_state[ROW_NOW]
    af.attitude_predict(att_state, att_cov, gyro, dt, params, omega)
    accel_corr = np.empty(3)   # gravity from the bias-corrected accelerometer (the bias is not a tilt too)
    for i in range(3):
        accel_corr[i] = accel[i] - x_now[ACCEL_BIAS_FRD_M_S2 + i]
    tilt_cov = np.empty((2, 2))
    R = np.empty((3, 3))       # body FRD -> NED of the attitude
    if not gps_tilt_aided(params, status):
        # no GPS velocity to observe the tilt: the accelerometer's direction does (PX4 EKF2
        # controlGravityFusion: only while no horizontal aiding is active), and the tilt error the
        # position filter starts from is this attitude's tilt uncertainty
        af.fuse_gravity(att_state, att_cov, accel_corr, accel_ned, params, status)
        af.world_tilt_covariance(q, att_cov, tilt_cov)
        af.quat_to_dcm(q, R)
        pf.set_tilt_covariance(pos_cov, tilt_cov, R)
    if mag_mode == MAG_FUSE and result & HAVE_MAG:
        if af.fuse_heading(att_state, att_cov, mag, params, status, False):
            result |= HEADING_FUSED
    a_ned_raw = np.empty(3)    # R f + g: the input of the position filter
    af.specific_force_to_ned(q, accel, a_ned_raw)
    h_rel = inputs[IN_BARO_HGT_M]
    if not math.isnan(h_rel):
        pf.push_baro(int(inputs[IN_BARO_T_US]), h_rel, baro_ring, ring_index)
    af.quat_to_dcm(q, R)       # the attitude the sample is rotated with
    pf.position_step(t_us, a_ned_raw, R, dt, pos_state, pos_cov, imu_ring, baro_ring, gps, ring_index, params,
                     status)
    tn, te = status[ST_TILT_CORR_N_RAD], status[ST_TILT_CORR_E_RAD]
    if tn != 0.0 or te != 0.0:           # the position filter's tilt correction: hand it to the attitude
        if gps_tilt_aided(params, status):   # with the tilt variance the GPS velocity left
            t = TILT_ERR_NE_RAD
            for i in range(2):
                for j in range(2):
                    tilt_cov[i, j] = pos_cov[t + i, t + j]
            af.apply_tilt_correction(att_state, att_cov, tn, te, tilt_cov, params)
        else:                                # (a baro fusion's through the correlations): the rotation only
            af.rotate_world(q, tn, te, 0.0)
        status[ST_TILT_CORR_N_RAD] = 0.0
        status[ST_TILT_CORR_E_RAD] = 0.0
    b = ACCEL_BIAS_FRD_M_S2
    bn, be, bd = x_now[b], x_now[b + 1], x_now[b + 2]
    for i in range(3):                   # kinematic acceleration: minus the body-frame bias in NED
        accel_ned[i] = a_ned_raw[i] - (R[i, 0] * bn + R[i, 1] * be + R[i, 2] * bd)
    publish_nav(att_state, pos_state, nav)
    if status[ST_GPS_DONE] != 0.0:
        status[ST_GPS_DONE] = 0.0
        result |= GPS_DONE
    return result


@njit(cache=True)
def publish_nav(att_state, pos_state, nav):
    """nav's attitude, position and velocity <- the filters' current ones (omega and the
    acceleration are written there directly by imu_step)."""
    for i in range(4):
        nav[NAV_Q_NED_FRD + i] = att_state[ATT_Q_NED_FRD + i]
    for i in range(3):
        nav[NAV_POS_NED_M + i] = pos_state[ROW_NOW, POS_NED_M + i]
        nav[NAV_VEL_NED_M_S + i] = pos_state[ROW_NOW, VEL_NED_M_S + i]
