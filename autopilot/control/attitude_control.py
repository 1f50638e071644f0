"""Thrust vector + yaw -> attitude setpoint; quaternion attitude P control -> body-rate setpoint.

Attitude setpoint (as PX4 ControlMath::bodyzToAttitude): body z is minus the thrust direction,
body x the horizontal heading direction made orthogonal to it, body y completes the frame.

Attitude control (as PX4 AttitudeControl): the reduced attitude first tilts the current
attitude onto the desired thrust axis by the shortest rotation; the remaining rotation about
that axis (yaw) is scaled by MC_YAW_WEIGHT; the error quaternion qe = q^-1 qd gives the rate
setpoint 2 sign(qe_w) qe_xyz times the per-axis P gains (MC_ROLL_P, MC_PITCH_P, MC_YAW_P),
each axis limited to MC_*RATE_MAX. The yaw gain is divided by the yaw weight so the yaw
response keeps MC_YAW_P (PX4 does the same). A yaw-rate feed-forward about the world z axis is
added in the body frame, then the limits again (PX4 AttitudeControl::update, yawspeed_setpoint).

Offboard attitude and body-rate setpoints (SET_ATTITUDE_TARGET) bypass the outer loops: the
thrust vector is the collective thrust along the body -z axis of the attitude flown
(`thrust_along_body_z`), and a body-rate setpoint replaces the attitude controller's output as it
comes (`pass_rates`): PX4 limits only its attitude controller's output to MC_*RATE_MAX
(mc_att_control AttitudeControl::setRateLimit); its rate controller flies ACRO's stick rates (up to
MC_ACRO_R_MAX / P_MAX / Y_MAX, mc_rate_control MulticopterRateControl) and an offboard
vehicle_rates_setpoint (mavlink_receiver SET_ATTITUDE_TARGET) without that limit.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.estimator.attitude_filter import quat_multiply, quat_to_dcm

# gains vector
A_ROLL_P, A_PITCH_P, A_YAW_P, A_YAW_WEIGHT = 0, 1, 2, 3
A_RATE_MAX = 4   # 3 entries, rad/s
A_SIZE = 7


@njit(cache=True)
def dcm_to_quat(R, q):
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q[0] = 0.25 * s
        q[1] = (R[2, 1] - R[1, 2]) / s
        q[2] = (R[0, 2] - R[2, 0]) / s
        q[3] = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q[0] = (R[2, 1] - R[1, 2]) / s
        q[1] = 0.25 * s
        q[2] = (R[0, 1] + R[1, 0]) / s
        q[3] = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q[0] = (R[0, 2] - R[2, 0]) / s
        q[1] = (R[0, 1] + R[1, 0]) / s
        q[2] = 0.25 * s
        q[3] = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q[0] = (R[1, 0] - R[0, 1]) / s
        q[1] = (R[0, 2] + R[2, 0]) / s
        q[2] = (R[1, 2] + R[2, 1]) / s
        q[3] = 0.25 * s
    if q[0] < 0.0:
        for i in range(4):
            q[i] = -q[i]


@njit(cache=True)
def attitude_from_thrust(thr_sp, yaw, q_sp):
    """Attitude whose body -z is along thr_sp (NED) and whose heading is yaw."""
    n = math.sqrt(thr_sp[0] ** 2 + thr_sp[1] ** 2 + thr_sp[2] ** 2)
    bz = np.empty(3)
    if n > 1e-9:
        for i in range(3):
            bz[i] = -thr_sp[i] / n
    else:
        bz[0] = 0.0
        bz[1] = 0.0
        bz[2] = 1.0
    yc = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    bx = np.array([yc[1] * bz[2] - yc[2] * bz[1], yc[2] * bz[0] - yc[0] * bz[2], yc[0] * bz[1] - yc[1] * bz[0]])
    if bz[2] < 0.0:
        for i in range(3):
            bx[i] = -bx[i]
    nx = math.sqrt(bx[0] ** 2 + bx[1] ** 2 + bx[2] ** 2)
    if nx < 1e-9:  # thrust horizontal and along the heading: any x orthogonal to it
        bx[0] = 0.0
        bx[1] = 0.0
        bx[2] = 1.0
        nx = 1.0
    for i in range(3):
        bx[i] /= nx
    by = np.array([bz[1] * bx[2] - bz[2] * bx[1], bz[2] * bx[0] - bz[0] * bx[2], bz[0] * bx[1] - bz[1] * bx[0]])
    R = np.empty((3, 3))
    for i in range(3):
        R[i, 0] = bx[i]
        R[i, 1] = by[i]
        R[i, 2] = bz[i]
    dcm_to_quat(R, q_sp)


@njit(cache=True)
def _quat_inverse(q, out):
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]


@njit(cache=True)
def attitude_control(q, q_sp, a, rate_sp):
    """Rate setpoint (body FRD, rad/s) from the attitude error (PX4 reduced/full attitude)."""
    R = np.empty((3, 3))
    Rd = np.empty((3, 3))
    quat_to_dcm(q, R)
    quat_to_dcm(q_sp, Rd)
    ez = np.array([R[0, 2], R[1, 2], R[2, 2]])
    ezd = np.array([Rd[0, 2], Rd[1, 2], Rd[2, 2]])
    # shortest rotation (world frame) taking ez to ezd
    dot = ez[0] * ezd[0] + ez[1] * ezd[1] + ez[2] * ezd[2]
    cx = ez[1] * ezd[2] - ez[2] * ezd[1]
    cy = ez[2] * ezd[0] - ez[0] * ezd[2]
    cz = ez[0] * ezd[1] - ez[1] * ezd[0]
    qd_red = np.empty(4)
    yaw_w = a[A_YAW_WEIGHT]
    qd = np.empty(4)
    if dot < -1.0 + 1e-6:
        # thrust axes opposite: the reduced attitude is undefined, fly the full attitude
        for i in range(4):
            qd[i] = q_sp[i]
    else:
        red = np.array([1.0 + dot, cx, cy, cz])
        nr = math.sqrt(red[0] ** 2 + red[1] ** 2 + red[2] ** 2 + red[3] ** 2)
        for i in range(4):
            red[i] /= nr
        quat_multiply(red, q, qd_red)
        # remaining rotation qd_red^-1 q_sp is about body z: scale its angle by the yaw weight
        inv = np.empty(4)
        _quat_inverse(qd_red, inv)
        q_mix = np.empty(4)
        quat_multiply(inv, q_sp, q_mix)
        if q_mix[0] < 0.0:
            for i in range(4):
                q_mix[i] = -q_mix[i]
        w = min(1.0, max(-1.0, q_mix[0]))
        z = min(1.0, max(-1.0, q_mix[3]))
        yaw_part = np.array([math.cos(yaw_w * math.acos(w)), 0.0, 0.0, math.sin(yaw_w * math.asin(z))])
        quat_multiply(qd_red, yaw_part, qd)
    qinv = np.empty(4)
    _quat_inverse(q, qinv)
    qe = np.empty(4)
    quat_multiply(qinv, qd, qe)
    sign = 1.0 if qe[0] >= 0.0 else -1.0
    gains = (a[A_ROLL_P], a[A_PITCH_P], a[A_YAW_P] / yaw_w if yaw_w > 1e-6 else 0.0)
    for i in range(3):
        r = 2.0 * sign * qe[1 + i] * gains[i]
        lim = a[A_RATE_MAX + i]
        rate_sp[i] = min(lim, max(-lim, r))


@njit(cache=True)
def add_yawspeed_feedforward(q, yawspeed_rad_s, a, rate_sp):
    """rate_sp += the world z axis in body FRD times yawspeed_rad_s (NaN: nothing), limited to
    MC_*RATE_MAX (PX4: rate_setpoint += q.inversed().dcm_z() * yawspeed_setpoint)."""
    if math.isnan(yawspeed_rad_s):
        return
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    for i in range(3):
        lim = a[A_RATE_MAX + i]
        rate_sp[i] = min(lim, max(-lim, rate_sp[i] + R[2, i] * yawspeed_rad_s))


@njit(cache=True)
def thrust_along_body_z(q, collective, thr_sp):
    """thr_sp (normalised, NED) <- collective (0..1) along the body -z axis of q = [w, x, y, z]
    (body FRD -> NED): the thrust vector of a multirotor flying attitude q (PX4 fill_thrust:
    thrust_body = (0, 0, -thrust))."""
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    for i in range(3):
        thr_sp[i] = -collective * R[i, 2]


@njit(cache=True)
def pass_rates(rates_in, rate_sp):
    """rate_sp <- rates_in (body FRD, rad/s), not limited by MC_*RATE_MAX (module docstring): the
    navigator bounds ACRO's rates by MC_ACRO_*_MAX; an offboard client's are its own."""
    for i in range(3):
        rate_sp[i] = rates_in[i]
