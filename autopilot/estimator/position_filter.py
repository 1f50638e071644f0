"""Position and velocity: a 12-state Kalman filter on a delayed time horizon.

State x = [p_ned (3) m, v_ned (3) m/s, b_acc_frd (3) m/s^2, h_off (1) m, phi (2) rad] (layout.py
POS_NED_M ... TILT_ERR_NE_RAD):
  p' = v,  v' = a_ned - R b_acc + phi x f_ned,  b_acc, h_off and phi random walks,
where a_ned = R f_frd + g is the accelerometer rotated into NED by the attitude filter (R its
rotation body -> NED, kept per buffered sample), and b_acc the accelerometer bias in the body
frame, where it is fixed (PX4 EKF2 too): a turn changes how it shows in NED, which is also what
separates it from a tilt error (a bias kept in NED would be wrong by twice its horizontal part
after a 180 deg turn, and the velocity error it integrates lasts as long as its learning time),
f_ned = a_ned - g, and phi = (phi_n, phi_e) is the error of that attitude's tilt, a small
rotation about north and east (R_true = (I + [phi x]) R). GPS velocity therefore observes the
tilt, as in an INS error-state filter (PX4 EKF2 does the same in one filter): after each
fusion the estimated phi is handed to the attitude filter with the variance it leaves
(attitude_filter.apply_tilt_correction, a Kalman update of its state that also moves the gyro
bias), the buffered IMU samples are re-rotated by it, and phi is reset to 0. While the attitude
filter's gravity fusion holds the tilt instead (no GPS velocity: imu_step.gps_tilt_aided), phi's
covariance is set from the attitude's tilt uncertainty and the accelerometer bias's
(set_tilt_covariance), so the first GPS velocity starts from the tilt uncertainty there is.
h_off is the offset of the height sensor that is not the reference (EKF2_HGT_REF):
  baro reference:  baro_h - h_ref = -p_d          gps_alt - h_ref = -p_d + h_off
  GPS reference:   baro_h - h_ref = -p_d + h_off  gps_alt - h_ref = -p_d
(h_ref: the altitude of local down = 0; for the GPS reference set at the first fix.)

GPS latency (EKF2_GPS_DELAY): as PX4's EKF2, the filter runs on a delayed horizon
t_now - delay. IMU samples wait in a ring buffer until the horizon reaches them; a GPS fix
received at t refers to t - delay and is fused when the horizon gets there; baro samples
(EKF2_BARO_DELAY) wait in their own ring. The current-time state (row ROW_NOW of pos_state) is the
delayed state (row ROW_HORIZON) propagated through the buffered IMU samples: after any correction
at the horizon it is re-derived by replaying them (replay_current), otherwise each new sample propagates it.

Noise: process noise rates as the attitude filter (PX4 figures per 10 ms step); GPS position
noise max(eph, EKF2_GPS_P_NOISE), height max(epv, 1.5 EKF2_GPS_P_NOISE) (PX4's vertical
floor), velocity EKF2_GPS_V_NOISE; baro EKF2_BARO_NOISE. Scalar sequential updates with
innovation gates (test ratio = innov^2 / (gate^2 S), fused when <= 1).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from autopilot.estimator.layout import (ACCEL_BIAS_FRD_M_S2, BARO_HGT_M, BARO_RING, BARO_T_US, G_ALT_M, G_POS_E_M,
                                        G_POS_N_M, G_VEL_N_M_S, GPS_MEAS, GPS_PENDING, GPS_T_US, GPS_USE_HGT,
                                        GPS_USE_POS, GPS_USE_VEL, GPS_VAR, HGT_OFFSET_M, IMU_RING,
                                        K_ACCEL_BIAS_LIM_M_S2, K_ACCEL_BIAS_VAR_RATE_M2_S5, K_BARO_VAR_M2,
                                        K_GPS_DELAY_US, K_HGT_GATE_SD, K_HGT_OFFSET_VAR_RATE_M2_S, K_HGT_REF_GPS,
                                        K_POS_GATE_SD, K_TILT_VAR_RATE_RAD2_S, K_VEL_GATE_SD,
                                        K_VEL_VAR_RATE_M2_S3, K_XY_AIDED, N_BARO_COLS, N_G, N_GPS, N_POS_ROWS,
                                        N_POS_STATE, N_RING_COLS, N_RING_INDEX, POS_NED_M, RI_BARO_COUNT, RI_BARO_HEAD,
                                        RI_IMU_COUNT, RI_IMU_HEAD, RING_ACCEL_NED_M_S2, RING_DT_S, RING_R_NED_FRD,
                                        RING_T_US, ROW_HORIZON, ROW_NOW, ST_GPS_DONE, ST_RATIO_BARO, ST_RATIO_GPS_HGT,
                                        ST_RATIO_POS, ST_RATIO_VEL, ST_T_BARO_FUSED_US, ST_T_GPS_HGT_FUSED_US,
                                        ST_T_HGT_REJECT_US, ST_T_HORIZON_US, ST_T_POS_FUSED_US, ST_T_POS_REJECT_US,
                                        ST_T_VEL_FUSED_US, ST_TILT_CORR_E_RAD, ST_TILT_CORR_N_RAD, TILT_ERR_NE_RAD,
                                        VEL_NED_M_S)
from contract.physical_constants import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2


@njit(cache=True, inline="always")
def _bias_ned(R, x, i):
    """Component i (NED) of the body-frame accelerometer bias, R b."""
    b = ACCEL_BIAS_FRD_M_S2
    return R[i, 0] * x[b] + R[i, 1] * x[b + 1] + R[i, 2] * x[b + 2]


@njit(cache=True, inline="always")
def _ring_rotation(ring, k, R):
    """R <- the body -> NED rotation stored with ring sample k."""
    for i in range(3):
        for j in range(3):
            R[i, j] = ring[k, RING_R_NED_FRD + 3 * i + j]


@njit(cache=True)
def _predict(x, P, a, R, dt, params):
    """One step of x' = F x + B a, P' = F P F^T + Q (in place); R: body -> NED of the sample."""
    h = 0.5 * dt * dt
    fx, fy, fz = a[0], a[1], a[2] - GRAVITY_M_S2      # specific force, NED
    phn, phe = x[TILT_ERR_NE_RAD], x[TILT_ERR_NE_RAD + 1]
    # phi x f with phi = (phn, phe, 0)
    tilt_acc = (phe * fz, -phn * fz, phn * fy - phe * fx)
    acc = np.empty(3)
    for i in range(3):
        acc[i] = a[i] - _bias_ned(R, x, i) + tilt_acc[i]
    for i in range(3):
        x[POS_NED_M + i] += x[VEL_NED_M_S + i] * dt + acc[i] * h
        x[VEL_NED_M_S + i] += acc[i] * dt
    # F = I + E with E[p, v] = dt, E[p, b] = -R dt^2/2, E[v, b] = -R dt, and the tilt
    # columns d(phi x f)/d(phi) times dt (velocity) and dt^2/2 (position)
    F = np.eye(N_POS_STATE)
    for i in range(3):
        F[POS_NED_M + i, VEL_NED_M_S + i] = dt
        for j in range(3):
            F[POS_NED_M + i, ACCEL_BIAS_FRD_M_S2 + j] = -R[i, j] * h
            F[VEL_NED_M_S + i, ACCEL_BIAS_FRD_M_S2 + j] = -R[i, j] * dt
    dvdphi = ((0.0, fz), (-fz, 0.0), (fy, -fx))
    for i in range(3):
        for j in range(2):
            F[VEL_NED_M_S + i, TILT_ERR_NE_RAD + j] = dvdphi[i][j] * dt
            F[POS_NED_M + i, TILT_ERR_NE_RAD + j] = dvdphi[i][j] * h
    Pn = F @ P @ F.T
    qv = params[K_VEL_VAR_RATE_M2_S3] * dt
    qb = params[K_ACCEL_BIAS_VAR_RATE_M2_S5] * dt
    for i in range(3):
        Pn[POS_NED_M + i, POS_NED_M + i] += qv * dt * dt / 3.0
        Pn[POS_NED_M + i, VEL_NED_M_S + i] += qv * dt * 0.5
        Pn[VEL_NED_M_S + i, POS_NED_M + i] += qv * dt * 0.5
        Pn[VEL_NED_M_S + i, VEL_NED_M_S + i] += qv
        Pn[ACCEL_BIAS_FRD_M_S2 + i, ACCEL_BIAS_FRD_M_S2 + i] += qb
    Pn[HGT_OFFSET_M, HGT_OFFSET_M] += params[K_HGT_OFFSET_VAR_RATE_M2_S] * dt
    Pn[TILT_ERR_NE_RAD, TILT_ERR_NE_RAD] += params[K_TILT_VAR_RATE_RAD2_S] * dt
    Pn[TILT_ERR_NE_RAD + 1, TILT_ERR_NE_RAD + 1] += params[K_TILT_VAR_RATE_RAD2_S] * dt
    for i in range(N_POS_STATE):
        for j in range(N_POS_STATE):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit(cache=True)
def _hold_horizontal(x, P, var_pos, var_vel):
    """Before horizontal aiding: keep north/east position and velocity at 0 with fixed variance.
    (The tilt error's variance is the attitude filter's then: set_tilt_covariance.)"""
    for i in (POS_NED_M, POS_NED_M + 1, VEL_NED_M_S, VEL_NED_M_S + 1):
        x[i] = 0.0
        for j in range(N_POS_STATE):
            P[i, j] = 0.0
            P[j, i] = 0.0
    P[POS_NED_M, POS_NED_M] = var_pos
    P[POS_NED_M + 1, POS_NED_M + 1] = var_pos
    P[VEL_NED_M_S, VEL_NED_M_S] = var_vel
    P[VEL_NED_M_S + 1, VEL_NED_M_S + 1] = var_vel


@njit(cache=True)
def set_tilt_covariance(P, cov_ne_rad2, R):
    """The tilt error's covariance while the attitude filter's gravity fusion holds the tilt (before
    GPS velocity observes it): the tilt it leaves is off by its own uncertainty cov_ne_rad2 (2x2,
    rotation about north and east) plus what the accelerometer bias error db does to the measured
    direction of gravity, phi = G db with G = [R[1, :], -R[0, :]] / g (the tilt whose phi x f
    cancels R db in hover, so the two leave no velocity error together). Hence
    P[phi, phi] = cov + G P[b, b] G^T and P[phi, x] = G P[b, x] for every other state x: the
    correlation PX4's one-filter EKF2 gets from fusing gravity with the bias-corrected
    accelerometer. R: body -> NED of the current attitude."""
    t, b = TILT_ERR_NE_RAD, ACCEL_BIAS_FRD_M_S2
    G = np.empty((2, 3))
    for k in range(3):
        G[0, k] = R[1, k] / GRAVITY_M_S2
        G[1, k] = -R[0, k] / GRAVITY_M_S2
    for i in range(2):
        for j in range(N_POS_STATE):
            if t <= j < t + 2:
                continue
            c = G[i, 0] * P[b, j] + G[i, 1] * P[b + 1, j] + G[i, 2] * P[b + 2, j]
            P[t + i, j] = c
            P[j, t + i] = c
    for i in range(2):
        for m in range(2):
            c = cov_ne_rad2[i, m]
            for k in range(3):
                c += G[i, k] * P[t + m, b + k]     # P[phi_m, b] = G[m] P[b, b] (written above)
            P[t + i, t + m] = c


@njit(cache=True)
def _fuse(x, P, i1, h1, i2, h2, innov, var, gate, dx):
    """Scalar update with H = h1 e_i1 + h2 e_i2 (i2 < 0: unused). Returns the test ratio; the
    state is updated (and dx accumulates the correction) only if ratio <= 1."""
    n = N_POS_STATE
    PHt = np.empty(n)
    for k in range(n):
        PHt[k] = P[k, i1] * h1
        if i2 >= 0:
            PHt[k] += P[k, i2] * h2
    S = h1 * PHt[i1] + var
    if i2 >= 0:
        S += h2 * PHt[i2]
    ratio = innov * innov / (gate * gate * S)
    if ratio > 1.0:
        return ratio
    for k in range(n):
        K = PHt[k] / S
        x[k] += K * innov
        dx[k] += K * innov
    for r in range(n):
        Kr = PHt[r] / S
        for c in range(n):
            P[r, c] -= Kr * PHt[c]
    return ratio


@njit(cache=True)
def _fuse_gps(x, P, gps, params, status, dx):
    """The pending fix (layout GPS_*), each part as its GPS_USE_* flag says."""
    t = status[ST_T_HORIZON_US]
    meas = gps[GPS_MEAS:GPS_MEAS + N_G]
    var = gps[GPS_VAR:GPS_VAR + N_G]
    if gps[GPS_USE_POS] != 0.0:
        r_n = _fuse(x, P, POS_NED_M, 1.0, -1, 0.0, meas[G_POS_N_M] - x[POS_NED_M], var[G_POS_N_M],
                    params[K_POS_GATE_SD], dx)
        r_e = _fuse(x, P, POS_NED_M + 1, 1.0, -1, 0.0, meas[G_POS_E_M] - x[POS_NED_M + 1], var[G_POS_E_M],
                    params[K_POS_GATE_SD], dx)
        status[ST_RATIO_POS] = max(r_n, r_e)
        if r_n <= 1.0 and r_e <= 1.0:
            status[ST_T_POS_FUSED_US] = t
            status[ST_T_POS_REJECT_US] = -1.0
        elif status[ST_T_POS_REJECT_US] < 0.0:
            status[ST_T_POS_REJECT_US] = t
    if gps[GPS_USE_VEL] != 0.0:
        worst = 0.0
        for i in range(3):
            r = _fuse(x, P, VEL_NED_M_S + i, 1.0, -1, 0.0, meas[G_VEL_N_M_S + i] - x[VEL_NED_M_S + i],
                      var[G_VEL_N_M_S + i], params[K_VEL_GATE_SD], dx)
            worst = max(worst, r)
        status[ST_RATIO_VEL] = worst
        if worst <= 1.0:
            status[ST_T_VEL_FUSED_US] = t
    if gps[GPS_USE_HGT] != 0.0:
        if params[K_HGT_REF_GPS] > 0.5:
            innov = meas[G_ALT_M] + x[POS_NED_M + 2]
            r = _fuse(x, P, POS_NED_M + 2, -1.0, -1, 0.0, innov, var[G_ALT_M], params[K_HGT_GATE_SD], dx)
        else:
            innov = meas[G_ALT_M] + x[POS_NED_M + 2] - x[HGT_OFFSET_M]
            r = _fuse(x, P, POS_NED_M + 2, -1.0, HGT_OFFSET_M, 1.0, innov, var[G_ALT_M], params[K_HGT_GATE_SD], dx)
        status[ST_RATIO_GPS_HGT] = r
        if r <= 1.0:
            status[ST_T_GPS_HGT_FUSED_US] = t
            status[ST_T_HGT_REJECT_US] = -1.0
        elif status[ST_T_HGT_REJECT_US] < 0.0:
            status[ST_T_HGT_REJECT_US] = t


@njit(cache=True)
def _fuse_baro(x, P, h_rel, params, status, dx):
    if params[K_HGT_REF_GPS] > 0.5:
        innov = h_rel + x[POS_NED_M + 2] - x[HGT_OFFSET_M]
        r = _fuse(x, P, POS_NED_M + 2, -1.0, HGT_OFFSET_M, 1.0, innov, params[K_BARO_VAR_M2], params[K_HGT_GATE_SD], dx)
    else:
        innov = h_rel + x[POS_NED_M + 2]
        r = _fuse(x, P, POS_NED_M + 2, -1.0, -1, 0.0, innov, params[K_BARO_VAR_M2], params[K_HGT_GATE_SD], dx)
    status[ST_RATIO_BARO] = r
    if r <= 1.0:
        status[ST_T_BARO_FUSED_US] = status[ST_T_HORIZON_US]


@njit(cache=True)
def position_step(t_us, a_ned, R, dt, pos_state, pos_cov, imu_ring, baro_ring, gps, ring_index, params, status):
    """One IMU sample: propagate the current state, advance the delayed horizon through the
    samples that are old enough, fusing due baro samples and the pending GPS fix on the way.

    a_ned: R f + g of the sample (NED, m/s^2); R: its body -> NED rotation; the arrays are laid
    out as estimator/layout.py says."""
    xy_aided = params[K_XY_AIDED] > 0.5
    x_now = pos_state[ROW_NOW]
    # current-time propagation
    hstep = 0.5 * dt * dt
    for i in range(3):
        acc = a_ned[i] - _bias_ned(R, x_now, i)
        x_now[POS_NED_M + i] += x_now[VEL_NED_M_S + i] * dt + acc * hstep
        x_now[VEL_NED_M_S + i] += acc * dt
    # push into the ring (overwrite the oldest when full: advance the horizon first)
    n = imu_ring.shape[0]
    if ring_index[RI_IMU_COUNT] == n:
        _advance_one(pos_state, pos_cov, imu_ring, baro_ring, gps, ring_index, params, status, xy_aided)
    k = (ring_index[RI_IMU_HEAD] + ring_index[RI_IMU_COUNT]) % n
    imu_ring[k, RING_T_US] = t_us
    for i in range(3):
        imu_ring[k, RING_ACCEL_NED_M_S2 + i] = a_ned[i]
        for j in range(3):
            imu_ring[k, RING_R_NED_FRD + 3 * i + j] = R[i, j]
    imu_ring[k, RING_DT_S] = dt
    ring_index[RI_IMU_COUNT] += 1
    # advance the horizon to t_now - delay
    horizon = t_us - int(params[K_GPS_DELAY_US])
    while ring_index[RI_IMU_COUNT] > 0 and imu_ring[ring_index[RI_IMU_HEAD], RING_T_US] <= horizon:
        _advance_one(pos_state, pos_cov, imu_ring, baro_ring, gps, ring_index, params, status, xy_aided)
    if not xy_aided:
        for i in (POS_NED_M, POS_NED_M + 1, VEL_NED_M_S, VEL_NED_M_S + 1):
            x_now[i] = 0.0


@njit(cache=True)
def _advance_one(pos_state, P, imu_ring, baro_ring, gps, ring_index, params, status, xy_aided):
    x = pos_state[ROW_HORIZON]
    n = imu_ring.shape[0]
    k = ring_index[RI_IMU_HEAD]
    Rk = np.empty((3, 3))
    _ring_rotation(imu_ring, k, Rk)
    _predict(x, P, imu_ring[k, RING_ACCEL_NED_M_S2:RING_ACCEL_NED_M_S2 + 3], Rk, imu_ring[k, RING_DT_S], params)
    t_h = imu_ring[k, RING_T_US]
    status[ST_T_HORIZON_US] = t_h
    ring_index[RI_IMU_HEAD] = (k + 1) % n
    ring_index[RI_IMU_COUNT] -= 1
    if not xy_aided:
        _hold_horizontal(x, P, 1.0, 0.25)
    dx = np.zeros(N_POS_STATE)
    corrected = False
    nb = baro_ring.shape[0]
    while ring_index[RI_BARO_COUNT] > 0 and baro_ring[ring_index[RI_BARO_HEAD], BARO_T_US] <= t_h:
        _fuse_baro(x, P, baro_ring[ring_index[RI_BARO_HEAD], BARO_HGT_M], params, status, dx)
        ring_index[RI_BARO_HEAD] = (ring_index[RI_BARO_HEAD] + 1) % nb
        ring_index[RI_BARO_COUNT] -= 1
        corrected = True
    if gps[GPS_PENDING] != 0.0 and gps[GPS_T_US] <= t_h:
        _fuse_gps(x, P, gps, params, status, dx)
        gps[GPS_PENDING] = 0.0
        status[ST_GPS_DONE] = 1.0
        corrected = True
    lim = params[K_ACCEL_BIAS_LIM_M_S2]
    for i in range(3):
        x[ACCEL_BIAS_FRD_M_S2 + i] = min(lim, max(-lim, x[ACCEL_BIAS_FRD_M_S2 + i]))
    phn, phe = x[TILT_ERR_NE_RAD], x[TILT_ERR_NE_RAD + 1]
    if phn != 0.0 or phe != 0.0:
        # hand the tilt correction to the attitude filter and re-rotate the buffered samples
        status[ST_TILT_CORR_N_RAD] += phn
        status[ST_TILT_CORR_E_RAD] += phe
        a, r = RING_ACCEL_NED_M_S2, RING_R_NED_FRD
        for m in range(ring_index[RI_IMU_COUNT]):
            j = (ring_index[RI_IMU_HEAD] + m) % n
            fx, fy, fz = imu_ring[j, a], imu_ring[j, a + 1], imu_ring[j, a + 2] - GRAVITY_M_S2
            imu_ring[j, a] += phe * fz
            imu_ring[j, a + 1] += -phn * fz
            imu_ring[j, a + 2] += phn * fy - phe * fx
            for c in range(3):          # R <- (I + [phi x]) R, phi = (phn, phe, 0)
                r0, r1, r2 = imu_ring[j, r + c], imu_ring[j, r + 3 + c], imu_ring[j, r + 6 + c]
                imu_ring[j, r + c] = r0 + phe * r2
                imu_ring[j, r + 3 + c] = r1 - phn * r2
                imu_ring[j, r + 6 + c] = r2 - phe * r0 + phn * r1
        x[TILT_ERR_NE_RAD] = 0.0
        x[TILT_ERR_NE_RAD + 1] = 0.0
    if corrected:   # without a correction the current row already equals the delayed one propagated
        replay_current(pos_state, imu_ring, ring_index)


@njit(cache=True)
def replay_current(pos_state, imu_ring, ring_index):
    """The current row <- the delayed row propagated through the buffered IMU samples (after a
    reset of the delayed state, so that the current state agrees with it)."""
    x, x_now = pos_state[ROW_HORIZON], pos_state[ROW_NOW]
    for i in range(N_POS_STATE):
        x_now[i] = x[i]
    n = imu_ring.shape[0]
    Rk = np.empty((3, 3))
    for m in range(ring_index[RI_IMU_COUNT]):
        k = (ring_index[RI_IMU_HEAD] + m) % n
        dt = imu_ring[k, RING_DT_S]
        _ring_rotation(imu_ring, k, Rk)
        for i in range(3):
            acc = imu_ring[k, RING_ACCEL_NED_M_S2 + i] - _bias_ned(Rk, x_now, i)
            x_now[POS_NED_M + i] += x_now[VEL_NED_M_S + i] * dt + 0.5 * acc * dt * dt
            x_now[VEL_NED_M_S + i] += acc * dt


@njit(cache=True)
def push_baro(t_us, h_rel, baro_ring, ring_index):
    """Queue a baro height (m above h_ref) measured at t_us; drops the oldest when full."""
    n = baro_ring.shape[0]
    if ring_index[RI_BARO_COUNT] == n:
        ring_index[RI_BARO_HEAD] = (ring_index[RI_BARO_HEAD] + 1) % n
        ring_index[RI_BARO_COUNT] -= 1
    k = (ring_index[RI_BARO_HEAD] + ring_index[RI_BARO_COUNT]) % n
    baro_ring[k, BARO_T_US] = t_us
    baro_ring[k, BARO_HGT_M] = h_rel
    ring_index[RI_BARO_COUNT] += 1


def new_buffers() -> dict[str, np.ndarray]:
    """Fresh arrays for one position filter (layout.py)."""
    gps = np.zeros(N_GPS)
    gps[GPS_VAR:GPS_VAR + N_G] = 1.0
    return {
        "pos_state": np.zeros((N_POS_ROWS, N_POS_STATE)), "pos_cov": np.zeros((N_POS_STATE, N_POS_STATE)),
        "imu_ring": np.zeros((IMU_RING, N_RING_COLS)), "baro_ring": np.zeros((BARO_RING, N_BARO_COLS)),
        "ring_index": np.zeros(N_RING_INDEX, dtype=np.int64), "gps": gps,
    }


def reset_covariance(P: np.ndarray, pos_var: float, vel_var: float, abias_var: float, hoff_var: float,
                     tilt_var: float) -> None:
    P[:] = 0.0
    P[TILT_ERR_NE_RAD, TILT_ERR_NE_RAD] = tilt_var
    P[TILT_ERR_NE_RAD + 1, TILT_ERR_NE_RAD + 1] = tilt_var
    for i in range(3):
        P[POS_NED_M + i, POS_NED_M + i] = pos_var
        P[VEL_NED_M_S + i, VEL_NED_M_S + i] = vel_var
        P[ACCEL_BIAS_FRD_M_S2 + i, ACCEL_BIAS_FRD_M_S2 + i] = abias_var
    P[HGT_OFFSET_M, HGT_OFFSET_M] = hoff_var
