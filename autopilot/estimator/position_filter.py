"""Position and velocity: a 12-state Kalman filter on a delayed time horizon.

State x = [p_ned (3) m, v_ned (3) m/s, b_acc_frd (3) m/s^2, h_off (1) m, phi (2) rad]:
  p' = v,  v' = a_ned - R b_acc + phi x f_ned,  b_acc, h_off and phi random walks,
where a_ned = R f_frd + g is the accelerometer rotated into NED by the attitude filter (R its
rotation body -> NED, kept per buffered sample), and b_acc the accelerometer bias in the body
frame, where it is fixed (PX4 EKF2 too): a turn changes how it shows in NED, which is also what
separates it from a tilt error (a bias kept in NED would be wrong by twice its horizontal part
after a 180 deg turn, and the velocity error it integrates lasts as long as its learning time),
f_ned = a_ned - g, and phi = (phi_n, phi_e) is the error of that attitude's tilt, a small
rotation about north and east (R_true = (I + [phi x]) R). GPS velocity therefore observes the
tilt, as in an INS error-state filter (PX4 EKF2 does the same in one filter): after each
fusion the estimated phi is handed to the attitude filter (a world-frame rotation of its
quaternion), the buffered IMU samples are re-rotated by it, and phi is reset to 0.
h_off is the offset of the height sensor that is not the reference (EKF2_HGT_REF):
  baro reference:  baro_h - h_ref = -p_d          gps_alt - h_ref = -p_d + h_off
  GPS reference:   baro_h - h_ref = -p_d + h_off  gps_alt - h_ref = -p_d
(h_ref: the altitude of local down = 0; for the GPS reference set at the first fix.)

GPS latency (EKF2_GPS_DELAY): as PX4's EKF2, the filter runs on a delayed horizon
t_now - delay. IMU samples wait in a ring buffer until the horizon reaches them; a GPS fix
received at t refers to t - delay and is fused when the horizon gets there; baro samples
(EKF2_BARO_DELAY) wait in their own ring. The current-time state x_c is the delayed state
propagated through the buffered IMU samples: after any correction at the horizon it is
re-derived by replaying them (replay_current), otherwise each new sample propagates it.

Noise: process noise rates as the attitude filter (PX4 figures per 10 ms step); GPS position
noise max(eph, EKF2_GPS_P_NOISE), height max(epv, 1.5 EKF2_GPS_P_NOISE) (PX4's vertical
floor), velocity EKF2_GPS_V_NOISE; baro EKF2_BARO_NOISE. Scalar sequential updates with
innovation gates (test ratio = innov^2 / (gate^2 S), fused when <= 1).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from contract.physical_constants import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2

N_STATES = 12
IX_P, IX_V, IX_B, IX_OFF, IX_PHI = 0, 3, 6, 9, 10
IMU_RING = 128     # > EKF2_GPS_DELAY max 300 ms at 250 Hz (75 samples)
BARO_RING = 128

# config indices
CFG_Q_VEL = 0          # (m/s)^2/s
CFG_Q_ABIAS = 1        # (m/s^2)^2/s
CFG_Q_HOFF = 2         # m^2/s
CFG_BARO_VAR = 3       # m^2
CFG_POS_GATE = 4       # SD
CFG_VEL_GATE = 5
CFG_HGT_GATE = 6
CFG_HGT_REF_GPS = 7    # 1.0: GPS is the height reference
CFG_DELAY_US = 8       # GPS delay
CFG_ABIAS_LIM = 9      # m/s^2
CFG_XY_AIDED = 10      # 1.0 once horizontal aiding started (else horizontal states held at 0)
CFG_Q_TILT = 11        # rad^2/s, tilt error random walk (gyro angle random walk)
CFG_TILT_VAR0 = 12     # rad^2, tilt error variance before aiding
CFG_SIZE = 13

# status indices
ST_T_HORIZON = 0       # us, time of the delayed horizon
ST_RATIO_POS = 1
ST_RATIO_VEL = 2
ST_RATIO_GPS_HGT = 3
ST_RATIO_BARO = 4
ST_T_POS_FUSED = 5     # us, horizon time of the last accepted fusion of each kind
ST_T_VEL_FUSED = 6
ST_T_GPS_HGT_FUSED = 7
ST_T_BARO_FUSED = 8
ST_GPS_DONE = 9        # 1.0 when the pending fix has been processed
ST_T_POS_REJECT = 10   # us, first rejection of a run of rejected GPS positions (-1: none)
ST_T_HGT_REJECT = 11
ST_TILT_N = 12         # rad, tilt correction (about north, east) not yet applied to the attitude
ST_TILT_E = 13
ST_SIZE = 14

# GPS slot: measurement values and variances
G_PN, G_PE, G_ALT, G_VN, G_VE, G_VD = 0, 1, 2, 3, 4, 5


@njit(cache=True, inline="always")
def _bias_ned(R, x, i):
    """Component i (NED) of the body-frame accelerometer bias, R b."""
    return R[i, 0] * x[IX_B] + R[i, 1] * x[IX_B + 1] + R[i, 2] * x[IX_B + 2]


@njit(cache=True)
def _predict(x, P, a, R, dt, cfg):
    """One step of x' = F x + B a, P' = F P F^T + Q (in place); R: body -> NED of the sample."""
    h = 0.5 * dt * dt
    fx, fy, fz = a[0], a[1], a[2] - GRAVITY_M_S2      # specific force, NED
    phn, phe = x[IX_PHI], x[IX_PHI + 1]
    # phi x f with phi = (phn, phe, 0)
    tilt_acc = (phe * fz, -phn * fz, phn * fy - phe * fx)
    acc = np.empty(3)
    for i in range(3):
        acc[i] = a[i] - _bias_ned(R, x, i) + tilt_acc[i]
    for i in range(3):
        x[IX_P + i] += x[IX_V + i] * dt + acc[i] * h
        x[IX_V + i] += acc[i] * dt
    # F = I + E with E[p, v] = dt, E[p, b] = -R dt^2/2, E[v, b] = -R dt, and the tilt
    # columns d(phi x f)/d(phi) times dt (velocity) and dt^2/2 (position)
    F = np.eye(N_STATES)
    for i in range(3):
        F[IX_P + i, IX_V + i] = dt
        for j in range(3):
            F[IX_P + i, IX_B + j] = -R[i, j] * h
            F[IX_V + i, IX_B + j] = -R[i, j] * dt
    dvdphi = ((0.0, fz), (-fz, 0.0), (fy, -fx))
    for i in range(3):
        for j in range(2):
            F[IX_V + i, IX_PHI + j] = dvdphi[i][j] * dt
            F[IX_P + i, IX_PHI + j] = dvdphi[i][j] * h
    Pn = F @ P @ F.T
    qv = cfg[CFG_Q_VEL] * dt
    qb = cfg[CFG_Q_ABIAS] * dt
    for i in range(3):
        Pn[IX_P + i, IX_P + i] += qv * dt * dt / 3.0
        Pn[IX_P + i, IX_V + i] += qv * dt * 0.5
        Pn[IX_V + i, IX_P + i] += qv * dt * 0.5
        Pn[IX_V + i, IX_V + i] += qv
        Pn[IX_B + i, IX_B + i] += qb
    Pn[IX_OFF, IX_OFF] += cfg[CFG_Q_HOFF] * dt
    Pn[IX_PHI, IX_PHI] += cfg[CFG_Q_TILT] * dt
    Pn[IX_PHI + 1, IX_PHI + 1] += cfg[CFG_Q_TILT] * dt
    for i in range(N_STATES):
        for j in range(N_STATES):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit(cache=True)
def _hold_horizontal(x, P, var_pos, var_vel, var_tilt):
    """Before horizontal aiding: keep north/east position and velocity at 0 with fixed variance,
    and the tilt error (unobservable without GPS velocity) at 0."""
    for i in (0, 1, 3, 4, IX_PHI, IX_PHI + 1):
        x[i] = 0.0
        for j in range(N_STATES):
            P[i, j] = 0.0
            P[j, i] = 0.0
    P[0, 0] = var_pos
    P[1, 1] = var_pos
    P[3, 3] = var_vel
    P[4, 4] = var_vel
    P[IX_PHI, IX_PHI] = var_tilt
    P[IX_PHI + 1, IX_PHI + 1] = var_tilt


@njit(cache=True)
def _fuse(x, P, i1, h1, i2, h2, innov, var, gate, dx):
    """Scalar update with H = h1 e_i1 + h2 e_i2 (i2 < 0: unused). Returns the test ratio; the
    state is updated (and dx accumulates the correction) only if ratio <= 1."""
    n = N_STATES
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
def _fuse_gps(x, P, meas, var, flags, cfg, status, dx):
    """flags: [use position, use velocity, use height]."""
    t = status[ST_T_HORIZON]
    if flags[0]:
        r_n = _fuse(x, P, 0, 1.0, -1, 0.0, meas[G_PN] - x[0], var[G_PN], cfg[CFG_POS_GATE], dx)
        r_e = _fuse(x, P, 1, 1.0, -1, 0.0, meas[G_PE] - x[1], var[G_PE], cfg[CFG_POS_GATE], dx)
        status[ST_RATIO_POS] = max(r_n, r_e)
        if r_n <= 1.0 and r_e <= 1.0:
            status[ST_T_POS_FUSED] = t
            status[ST_T_POS_REJECT] = -1.0
        elif status[ST_T_POS_REJECT] < 0.0:
            status[ST_T_POS_REJECT] = t
    if flags[1]:
        worst = 0.0
        for i in range(3):
            r = _fuse(x, P, IX_V + i, 1.0, -1, 0.0, meas[G_VN + i] - x[IX_V + i], var[G_VN + i],
                      cfg[CFG_VEL_GATE], dx)
            worst = max(worst, r)
        status[ST_RATIO_VEL] = worst
        if worst <= 1.0:
            status[ST_T_VEL_FUSED] = t
    if flags[2]:
        if cfg[CFG_HGT_REF_GPS] > 0.5:
            innov = meas[G_ALT] + x[2]
            r = _fuse(x, P, 2, -1.0, -1, 0.0, innov, var[G_ALT], cfg[CFG_HGT_GATE], dx)
        else:
            innov = meas[G_ALT] + x[2] - x[IX_OFF]
            r = _fuse(x, P, 2, -1.0, IX_OFF, 1.0, innov, var[G_ALT], cfg[CFG_HGT_GATE], dx)
        status[ST_RATIO_GPS_HGT] = r
        if r <= 1.0:
            status[ST_T_GPS_HGT_FUSED] = t
            status[ST_T_HGT_REJECT] = -1.0
        elif status[ST_T_HGT_REJECT] < 0.0:
            status[ST_T_HGT_REJECT] = t


@njit(cache=True)
def _fuse_baro(x, P, h_rel, cfg, status, dx):
    if cfg[CFG_HGT_REF_GPS] > 0.5:
        innov = h_rel + x[2] - x[IX_OFF]
        r = _fuse(x, P, 2, -1.0, IX_OFF, 1.0, innov, cfg[CFG_BARO_VAR], cfg[CFG_HGT_GATE], dx)
    else:
        innov = h_rel + x[2]
        r = _fuse(x, P, 2, -1.0, -1, 0.0, innov, cfg[CFG_BARO_VAR], cfg[CFG_HGT_GATE], dx)
    status[ST_RATIO_BARO] = r
    if r <= 1.0:
        status[ST_T_BARO_FUSED] = status[ST_T_HORIZON]


@njit(cache=True)
def position_step(t_us, a_ned, R, dt, x, P, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx,
                  baro_t, baro_h, baro_idx, gps_t, gps_meas, gps_var, gps_flags, cfg, status):
    """One IMU sample: propagate the current state, advance the delayed horizon through the
    samples that are old enough, fusing due baro samples and the pending GPS fix on the way.

    ring_idx = [head, count]; baro_idx = [head, count]; gps_t[0] = measurement time (us) of the
    pending fix, gps_flags[3] = 1 while pending."""
    xy_aided = cfg[CFG_XY_AIDED] > 0.5
    # current-time propagation
    hstep = 0.5 * dt * dt
    for i in range(3):
        acc = a_ned[i] - _bias_ned(R, xc, i)
        xc[IX_P + i] += xc[IX_V + i] * dt + acc * hstep
        xc[IX_V + i] += acc * dt
    # push into the ring (overwrite the oldest when full: advance the horizon first)
    n = ring_t.shape[0]
    if ring_idx[1] == n:
        _advance_one(x, P, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx, baro_t, baro_h, baro_idx, gps_t,
                     gps_meas, gps_var, gps_flags, cfg, status, xy_aided)
    k = (ring_idx[0] + ring_idx[1]) % n
    ring_t[k] = t_us
    for i in range(3):
        ring_a[k, i] = a_ned[i]
        for j in range(3):
            ring_R[k, i, j] = R[i, j]
    ring_dt[k] = dt
    ring_idx[1] += 1
    # advance the horizon to t_now - delay
    horizon = t_us - int(cfg[CFG_DELAY_US])
    while ring_idx[1] > 0 and ring_t[ring_idx[0]] <= horizon:
        _advance_one(x, P, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx, baro_t, baro_h, baro_idx, gps_t,
                     gps_meas, gps_var, gps_flags, cfg, status, xy_aided)
    if not xy_aided:
        for i in (0, 1, 3, 4):
            xc[i] = 0.0


@njit(cache=True)
def _advance_one(x, P, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx, baro_t, baro_h, baro_idx, gps_t,
                 gps_meas, gps_var, gps_flags, cfg, status, xy_aided):
    n = ring_t.shape[0]
    k = ring_idx[0]
    _predict(x, P, ring_a[k], ring_R[k], ring_dt[k], cfg)
    t_h = ring_t[k]
    status[ST_T_HORIZON] = t_h
    ring_idx[0] = (k + 1) % n
    ring_idx[1] -= 1
    if not xy_aided:
        _hold_horizontal(x, P, 1.0, 0.25, cfg[CFG_TILT_VAR0])
    dx = np.zeros(N_STATES)
    corrected = False
    nb = baro_t.shape[0]
    while baro_idx[1] > 0 and baro_t[baro_idx[0]] <= t_h:
        _fuse_baro(x, P, baro_h[baro_idx[0]], cfg, status, dx)
        baro_idx[0] = (baro_idx[0] + 1) % nb
        baro_idx[1] -= 1
        corrected = True
    if gps_flags[3] and gps_t[0] <= t_h:
        _fuse_gps(x, P, gps_meas, gps_var, gps_flags, cfg, status, dx)
        gps_flags[3] = 0
        status[ST_GPS_DONE] = 1.0
        corrected = True
    lim = cfg[CFG_ABIAS_LIM]
    for i in range(3):
        x[IX_B + i] = min(lim, max(-lim, x[IX_B + i]))
    phn, phe = x[IX_PHI], x[IX_PHI + 1]
    if phn != 0.0 or phe != 0.0:
        # hand the tilt correction to the attitude filter and re-rotate the buffered samples
        status[ST_TILT_N] += phn
        status[ST_TILT_E] += phe
        for m in range(ring_idx[1]):
            j = (ring_idx[0] + m) % n
            fx, fy, fz = ring_a[j, 0], ring_a[j, 1], ring_a[j, 2] - GRAVITY_M_S2
            ring_a[j, 0] += phe * fz
            ring_a[j, 1] += -phn * fz
            ring_a[j, 2] += phn * fy - phe * fx
            for c in range(3):          # R <- (I + [phi x]) R, phi = (phn, phe, 0)
                r0, r1, r2 = ring_R[j, 0, c], ring_R[j, 1, c], ring_R[j, 2, c]
                ring_R[j, 0, c] = r0 + phe * r2
                ring_R[j, 1, c] = r1 - phn * r2
                ring_R[j, 2, c] = r2 - phe * r0 + phn * r1
        x[IX_PHI] = 0.0
        x[IX_PHI + 1] = 0.0
    if corrected:   # without a correction x_c already equals the delayed state propagated
        replay_current(x, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx)


@njit(cache=True)
def replay_current(x, xc, ring_t, ring_a, ring_R, ring_dt, ring_idx):
    """x_c <- the delayed state propagated through the buffered IMU samples (after a reset of
    the delayed state, so that the current state agrees with it)."""
    for i in range(N_STATES):
        xc[i] = x[i]
    n = ring_t.shape[0]
    for m in range(ring_idx[1]):
        k = (ring_idx[0] + m) % n
        dt = ring_dt[k]
        Rk = ring_R[k]
        for i in range(3):
            acc = ring_a[k, i] - _bias_ned(Rk, xc, i)
            xc[IX_P + i] += xc[IX_V + i] * dt + 0.5 * acc * dt * dt
            xc[IX_V + i] += acc * dt


@njit(cache=True)
def push_baro(t_us, h_rel, baro_t, baro_h, baro_idx):
    """Queue a baro height (m above h_ref) measured at t_us; drops the oldest when full."""
    n = baro_t.shape[0]
    if baro_idx[1] == n:
        baro_idx[0] = (baro_idx[0] + 1) % n
        baro_idx[1] -= 1
    k = (baro_idx[0] + baro_idx[1]) % n
    baro_t[k] = t_us
    baro_h[k] = h_rel
    baro_idx[1] += 1


def new_buffers() -> dict[str, np.ndarray]:
    """Fresh arrays for one position filter."""
    return {
        "x": np.zeros(N_STATES), "P": np.zeros((N_STATES, N_STATES)), "xc": np.zeros(N_STATES),
        "ring_t": np.zeros(IMU_RING, dtype=np.int64), "ring_a": np.zeros((IMU_RING, 3)),
        "ring_R": np.zeros((IMU_RING, 3, 3)),
        "ring_dt": np.zeros(IMU_RING), "ring_idx": np.zeros(2, dtype=np.int64),
        "baro_t": np.zeros(BARO_RING, dtype=np.int64), "baro_h": np.zeros(BARO_RING),
        "baro_idx": np.zeros(2, dtype=np.int64),
        "gps_t": np.zeros(1, dtype=np.int64), "gps_meas": np.zeros(6), "gps_var": np.ones(6),
        "gps_flags": np.zeros(4, dtype=np.int64),
        "cfg": np.zeros(CFG_SIZE), "status": np.zeros(ST_SIZE),
    }


def reset_covariance(P: np.ndarray, pos_var: float, vel_var: float, abias_var: float, hoff_var: float,
                     tilt_var: float) -> None:
    P[:] = 0.0
    P[IX_PHI, IX_PHI] = tilt_var
    P[IX_PHI + 1, IX_PHI + 1] = tilt_var
    for i in range(3):
        P[IX_P + i, IX_P + i] = pos_var
        P[IX_V + i, IX_V + i] = vel_var
        P[IX_B + i, IX_B + i] = abias_var
    P[IX_OFF, IX_OFF] = hoff_var


def math_isfinite3(v) -> bool:
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])
