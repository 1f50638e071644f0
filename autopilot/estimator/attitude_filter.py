"""Attitude: a multiplicative EKF on the quaternion with gyro bias (6 error states).

Error state: dtheta (rad, body frame, q_true = q * exp(dtheta)) and dbias (rad/s).
- predict with the bias-corrected gyro; process noise from EKF2_GYR_NOISE and EKF2_GYR_B_NOISE;
- tilt without horizontal aiding (before the first GPS fix, or GPS velocity not fused for
  imu_step.GPS_TILT_AID_TIMEOUT_US): the accelerometer's direction as an observation of "down"
  in the body frame, h = R^T e_z, H = [h x]. On a multirotor the accelerometer sees thrust +
  drag, whose direction equals gravity only on average, so the observation is weak:
  EKF2_GRAV_NOISE (g0, i.e. rad of direction), inflated by the specific-force magnitude error
  (|f| - g) / g and by the estimated horizontal acceleration (ACCEL_DEWEIGHT);
- tilt with GPS velocity (PX4 EKF2 controlGravityFusion fuses gravity only while no horizontal
  aiding is active): the position filter's estimate of this attitude's tilt error, with the
  variance it leaves, applied by apply_tilt_correction as the Kalman update of the whole state,
  so the gyro bias follows through its correlation with the tilt. Fusing gravity as well pulled
  the tilt toward the thrust direction in every sustained acceleration (a 20 m square at 5 m/s,
  perfect sensors: 2.8 deg of tilt error, 0.35 m/s RMS of velocity error; 0.02 m/s without);
- heading: magnetic heading, psi = declination - atan2 of the field rotated into NED; it
  corrects yaw only (the correction is projected onto rotation about NED down).

Noise convention: PX4's EKF2 figures are 1-sigma per 10 ms prediction step (EKF2_PREDICT_US
default), so a figure sigma becomes a variance rate sigma^2 * 0.01 s per second here,
independent of the IMU rate.

State and covariance: att_state [q (4) [w, x, y, z] body FRD -> NED, gyro bias (3) rad/s] and
att_cov (6, 6) over [dtheta, dbias], laid out as estimator/layout.py says (ATT_*), updated in place
by the kernels.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.estimator.layout import (ATT_GYRO_BIAS_FRD_RAD_S, ATT_Q_NED_FRD, K_GRAVITY_DIR_VAR_RAD2,
                                        K_GYRO_ANGLE_VAR_RATE_RAD2_S, K_GYRO_BIAS_LIM_RAD_S,
                                        K_GYRO_BIAS_VAR_RATE_RAD2_S3, K_HEADING_GATE_SD, K_HEADING_VAR_RAD2,
                                        K_MAG_DECL_RAD, ST_GRAV_ANGLE_RAD, ST_HEAD_FUSED, ST_HEAD_INNOV_RAD,
                                        ST_HEAD_RATIO)
from contract.physical_constants import STANDARD_GRAVITY_M_S2

PX4_PREDICT_PERIOD_S = 0.01         # PX4 EKF2_PREDICT_US default (10000 us)
# While the vehicle accelerates horizontally its specific force leans a_h/g rad away from
# gravity; that angle (from the estimated a_h, itself tied to the tilt) counts twice as
# observation noise, so 0.2 g of manoeuvring acceleration cuts the observation's weight ~17-fold
# and the tilt rides on the gyro. Only without horizontal aiding (with it the GPS velocity holds
# the tilt and gravity is not fused). Project choice, from closed-loop transits at 5 m/s, made
# when gravity was fused in aided flight too (factor 0 let the tilt wander during them).
ACCEL_DEWEIGHT = 2.0

@njit(cache=True)
def quat_multiply(a, b, out):
    w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    out[0] = w
    out[1] = x
    out[2] = y
    out[3] = z


@njit(cache=True)
def quat_to_dcm(q, R):
    """R rotates body vectors into NED (q = [w, x, y, z], unit)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def _rotation_quat(rx, ry, rz, small_angle_rad):
    """exp([rx, ry, rz]) as a unit quaternion [w, x, y, z]; first order below small_angle_rad."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    dq = np.empty(4)
    if angle > small_angle_rad:
        s = math.sin(0.5 * angle) / angle
        dq[0] = math.cos(0.5 * angle)
    else:
        s = 0.5
        dq[0] = 1.0
    dq[1] = rx * s
    dq[2] = ry * s
    dq[3] = rz * s
    return dq


@njit(cache=True)
def _store_normalised(out, q):
    """q <- out / |out| with a non-negative scalar part."""
    n = math.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2 + out[3] ** 2)
    if out[0] < 0.0:
        n = -n
    for i in range(4):
        q[i] = out[i] / n


@njit(cache=True)
def _rotate_body(q, rx, ry, rz):
    """q <- q * exp([rx, ry, rz]) (rotation vector in the body frame), renormalised."""
    out = np.empty(4)
    quat_multiply(q, _rotation_quat(rx, ry, rz, 1e-9), out)
    _store_normalised(out, q)


@njit(cache=True)
def euler_to_quat(roll, pitch, yaw, q):
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    q[0] = cr * cp * cy + sr * sp * sy
    q[1] = sr * cp * cy - cr * sp * sy
    q[2] = cr * sp * cy + sr * cp * sy
    q[3] = cr * cp * sy - sr * sp * cy


@njit(cache=True)
def wrap_pi(a):
    while a > math.pi:
        a -= 2.0 * math.pi
    while a < -math.pi:
        a += 2.0 * math.pi
    return a


@njit(cache=True)
def align_from_accel_mag(accel, mag, has_mag, decl_rad, q):
    """Initial attitude: roll/pitch from the down direction -accel/|accel|, yaw from the tilt-
    compensated magnetic heading (0 without mag). Returns False for an unusable accel."""
    n = math.sqrt(accel[0] ** 2 + accel[1] ** 2 + accel[2] ** 2)
    if n < 0.5 * STANDARD_GRAVITY_M_S2:
        return False
    dx, dy, dz = -accel[0] / n, -accel[1] / n, -accel[2] / n
    roll = math.atan2(dy, dz)
    pitch = math.atan2(-dx, math.sqrt(dy * dy + dz * dz))
    yaw = 0.0
    if has_mag:
        yaw = heading_from_mag(roll, pitch, mag, decl_rad)
    euler_to_quat(roll, pitch, yaw, q)
    return True


@njit(cache=True)
def heading_from_mag(roll, pitch, mag, decl_rad):
    """Yaw (rad from true north) from the body field and roll/pitch (ZYX Euler)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    # level-frame field: Ry(pitch) Rx(roll) m_body
    my1 = cr * mag[1] - sr * mag[2]
    mz1 = sr * mag[1] + cr * mag[2]
    mx2 = cp * mag[0] + sp * mz1
    return wrap_pi(decl_rad - math.atan2(my1, mx2))


@njit(cache=True)
def attitude_predict(att_state, P, gyro, dt, params, omega_out):
    """Propagate q with the bias-corrected gyro, P with F P F^T + Q. omega_out <- gyro - bias."""
    q = att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4]
    bias = att_state[ATT_GYRO_BIAS_FRD_RAD_S:ATT_GYRO_BIAS_FRD_RAD_S + 3]
    wx = gyro[0] - bias[0]
    wy = gyro[1] - bias[1]
    wz = gyro[2] - bias[2]
    omega_out[0] = wx
    omega_out[1] = wy
    omega_out[2] = wz
    _rotate_body(q, wx * dt, wy * dt, wz * dt)
    # F = [[I - [w x] dt, -I dt], [0, I]]
    F = np.eye(6)
    F[0, 1] = wz * dt
    F[0, 2] = -wy * dt
    F[1, 0] = -wz * dt
    F[1, 2] = wx * dt
    F[2, 0] = wy * dt
    F[2, 1] = -wx * dt
    for i in range(3):
        F[i, 3 + i] = -dt
    FP = F @ P
    Pn = FP @ F.T
    qa = params[K_GYRO_ANGLE_VAR_RATE_RAD2_S] * dt
    qb = params[K_GYRO_BIAS_VAR_RATE_RAD2_S3] * dt
    for i in range(3):
        Pn[i, i] += qa
        Pn[3 + i, 3 + i] += qb
    for i in range(6):
        for j in range(6):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit(cache=True)
def _apply_correction(att_state, dx, bias_lim):
    _rotate_body(att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4], dx[0], dx[1], dx[2])
    for i in range(3):
        b = att_state[ATT_GYRO_BIAS_FRD_RAD_S + i] + dx[3 + i]
        att_state[ATT_GYRO_BIAS_FRD_RAD_S + i] = min(bias_lim, max(-bias_lim, b))


@njit(cache=True)
def fuse_gravity(att_state, P, accel, accel_ned, params, status):
    """Accelerometer direction as a (weak) observation of body-frame down."""
    q = att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4]
    n = math.sqrt(accel[0] ** 2 + accel[1] ** 2 + accel[2] ** 2)
    if n < 1e-3:
        return
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    h = np.array([R[2, 0], R[2, 1], R[2, 2]])   # R^T e_z: NED down in body
    y = np.array([-accel[0] / n, -accel[1] / n, -accel[2] / n])
    dot = min(1.0, max(-1.0, h[0] * y[0] + h[1] * y[1] + h[2] * y[2]))
    status[ST_GRAV_ANGLE_RAD] = math.acos(dot)
    mag_err = (n - STANDARD_GRAVITY_M_S2) / STANDARD_GRAVITY_M_S2
    # while the vehicle accelerates horizontally the specific force leans away from gravity by
    # a_h / g rad; de-weight the observation by that angle times ACCEL_DEWEIGHT
    ah2 = (accel_ned[0] ** 2 + accel_ned[1] ** 2) / STANDARD_GRAVITY_M_S2 ** 2
    var = params[K_GRAVITY_DIR_VAR_RAD2] + mag_err * mag_err + ACCEL_DEWEIGHT ** 2 * ah2
    # H = [[h x], 0]; three scalar updates with the same linearisation
    H = np.zeros((3, 6))
    H[0, 1] = -h[2]
    H[0, 2] = h[1]
    H[1, 0] = h[2]
    H[1, 2] = -h[0]
    H[2, 0] = -h[1]
    H[2, 1] = h[0]
    dx = np.zeros(6)
    for k in range(3):
        innov = y[k] - h[k]
        for j in range(6):  # innovation of the already-corrected linear model
            innov -= H[k, j] * dx[j]
        PHt = P @ H[k]
        S = H[k] @ PHt + var
        K = PHt / S
        for j in range(6):
            dx[j] += K[j] * innov
        for i in range(6):
            for j in range(6):
                P[i, j] -= K[i] * PHt[j]
    _apply_correction(att_state, dx, params[K_GYRO_BIAS_LIM_RAD_S])


@njit(cache=True)
def world_tilt_covariance(q, P, out):
    """out (2x2) <- the covariance of the attitude's rotation error about NED north and east, rad^2
    (the tilt part of R P_rot R^T)."""
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    for k in range(2):
        for m in range(2):
            acc = 0.0
            for i in range(3):
                for j in range(3):
                    acc += R[k, i] * P[i, j] * R[m, j]
            out[k, m] = acc


@njit(cache=True)
def apply_tilt_correction(att_state, P, tilt_n_rad, tilt_e_rad, cov_post_ne_rad2, params):
    """The position filter's GPS-velocity estimate of this attitude's tilt error (rotation about
    NED north and east, rad) with the covariance it leaves (2x2, rad^2), applied as the Kalman
    update of the whole attitude state that moves the tilt by exactly that and takes its
    uncertainty to that: with psi = Hw e the tilt part of the error e, S = Hw P Hw^T and
    K = P Hw^T S^-1, e += K psi_hat and P -= K (S - cov_post) K^T. The gyro bias moves through
    its correlation with the tilt (GPS velocity observes it, as in PX4's one-filter EKF2), and
    the attitude covariance stays the tilt uncertainty the GPS velocity left."""
    q = att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4]
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    PHt = np.zeros((6, 2))        # P Hw^T; Hw = [[R[0, :], 0], [R[1, :], 0]] (world N/E of the rotation error)
    for i in range(6):
        for k in range(2):
            for j in range(3):
                PHt[i, k] += P[i, j] * R[k, j]
    S = np.zeros((2, 2))
    for k in range(2):
        for m in range(2):
            for j in range(3):
                S[k, m] += R[k, j] * PHt[j, m]
    det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    if not det > 0.0:
        return
    Si = np.empty((2, 2))
    Si[0, 0], Si[1, 1] = S[1, 1] / det, S[0, 0] / det
    Si[0, 1], Si[1, 0] = -S[0, 1] / det, -S[1, 0] / det
    K = PHt @ Si
    # P - K S K^T (the Schur complement: PSD) + K cov_post K^T: PSD whichever of S, cov_post is larger
    Pn = P - K @ (S - cov_post_ne_rad2) @ K.T
    for i in range(6):
        for j in range(6):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])
    dx = np.empty(6)
    for i in range(6):
        dx[i] = K[i, 0] * tilt_n_rad + K[i, 1] * tilt_e_rad
    _apply_correction(att_state, dx, params[K_GYRO_BIAS_LIM_RAD_S])


@njit(cache=True)
def fuse_heading(att_state, P, mag, params, status, force_reset):
    """Magnetic heading, yaw only. Returns True if fused (or reset)."""
    q = att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4]
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    me_x = R[0, 0] * mag[0] + R[0, 1] * mag[1] + R[0, 2] * mag[2]
    me_y = R[1, 0] * mag[0] + R[1, 1] * mag[1] + R[1, 2] * mag[2]
    status[ST_HEAD_FUSED] = 0.0
    if me_x * me_x + me_y * me_y < 1e-6:
        return False
    innov = wrap_pi(params[K_MAG_DECL_RAD] - math.atan2(me_y, me_x))
    status[ST_HEAD_INNOV_RAD] = innov
    H = np.zeros(6)
    H[0] = R[2, 0]
    H[1] = R[2, 1]
    H[2] = R[2, 2]
    PHt = P @ H
    S = H @ PHt + params[K_HEADING_VAR_RAD2]
    ratio = innov * innov / (params[K_HEADING_GATE_SD] ** 2 * S)
    status[ST_HEAD_RATIO] = ratio
    if force_reset:
        _rotate_world_z(q, innov)
        status[ST_HEAD_FUSED] = 1.0
        return True
    if ratio > 1.0:
        return False
    K = PHt / S
    # keep only rotation about NED down (and the bias along it): the mag corrects yaw only
    for block in range(2):
        o = 3 * block
        wz = R[2, 0] * K[o] + R[2, 1] * K[o + 1] + R[2, 2] * K[o + 2]
        K[o] = R[2, 0] * wz
        K[o + 1] = R[2, 1] * wz
        K[o + 2] = R[2, 2] * wz
    # Joseph form for the projected (sub-optimal) gain
    A = np.eye(6)
    for i in range(6):
        for j in range(6):
            A[i, j] -= K[i] * H[j]
    Pn = A @ P @ A.T
    for i in range(6):
        for j in range(6):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i]) + K[i] * K[j] * params[K_HEADING_VAR_RAD2]
    dx = K * innov
    _apply_correction(att_state, dx, params[K_GYRO_BIAS_LIM_RAD_S])
    status[ST_HEAD_FUSED] = 1.0
    return True


@njit(cache=True)
def _rotate_world_z(q, angle):
    """q <- exp(angle about NED down) * q."""
    rotate_world(q, 0.0, 0.0, angle)


@njit(cache=True)
def rotate_world(q, rx, ry, rz):
    """q <- exp([rx, ry, rz]) * q: a rotation vector in the NED frame applied to the attitude."""
    out = np.empty(4)
    quat_multiply(_rotation_quat(rx, ry, rz, 1e-12), q, out)
    _store_normalised(out, q)


@njit(cache=True)
def world_attitude_std(q, P, out):
    """1-sigma tilt (max of the NED x/y rotation std) and yaw (NED z) -> out[0], out[1]."""
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    Pw = R @ np.ascontiguousarray(P[:3, :3]) @ R.T
    out[0] = math.sqrt(max(0.0, max(Pw[0, 0], Pw[1, 1])))
    out[1] = math.sqrt(max(0.0, Pw[2, 2]))


@njit(cache=True)
def specific_force_to_ned(q, accel, out):
    """out <- R(q) accel + g: the kinematic acceleration the accelerometer implies, NED."""
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    for i in range(3):
        out[i] = R[i, 0] * accel[0] + R[i, 1] * accel[1] + R[i, 2] * accel[2]
    out[2] += STANDARD_GRAVITY_M_S2
