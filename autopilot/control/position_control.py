"""Position P -> velocity PID -> acceleration -> normalised thrust vector (as PX4 PositionControl).

- velocity setpoint: MPC_XY_P / MPC_Z_P times the position error plus the feed-forward, on the
  axes with a position setpoint; the feed-forward alone elsewhere (NaN: 0, stop). Horizontal
  magnitude limited to MPC_XY_VEL_MAX, vertical to [-MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN] (each
  possibly tightened by the setpoint's own limits). An axis with neither a position nor a
  velocity but an acceleration is under acceleration control: its velocity setpoint is NaN, its
  acceleration setpoint the feed-forward alone (no P, I or D term) and its integrator is held
  (PX4 PositionControl::_velocityControl: the NaN PID term is dropped by addIfNotNanVector3f, the
  NaN velocity error zeroed by setZeroIfNanVector3f before the integrator update; offboard
  acceleration setpoints);
- acceleration setpoint: P (MPC_*_VEL_P_ACC) on the velocity error, integrator (MPC_*_VEL_I_ACC),
  minus D (MPC_*_VEL_D_ACC) times the estimated acceleration (D on measurement), low-passed at
  MPC_VELD_LP (PX4's cutoff for the velocity derivative, 5 Hz) so that a shock (touchdown) does
  not become a tilt command;
- thrust: body z from the acceleration with gravity decoupled, tilt limited to MPC_TILTMAX_AIR;
  collective from MPC_THR_HOVER (normalised thrust per g), clamped to [MPC_THR_MIN, MPC_THR_MAX]
  vertically, the horizontal part limited to what remains of MPC_THR_MAX;
- feed-forward: the setpoint's acceleration (PX4: acceleration setpoint = feed-forward + PID;
  NaN counts as 0) plus the acceleration that cancels the rotors' own in-plane force (the tilted
  tail rotor of a tricopter), so the trim roll is there without waiting for the integrator;
- anti-windup: the vertical integrator stops when the collective saturates in the direction of
  the error; the horizontal one is fed the error minus (2 / P) times the acceleration the
  thrust limit took away (PX4's tracking anti-windup).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from contract.physical_constants import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2


# gains / limits vector
G_XY_P, G_Z_P = 0, 1
G_XY_VEL_P, G_XY_VEL_I, G_XY_VEL_D = 2, 3, 4
G_Z_VEL_P, G_Z_VEL_I, G_Z_VEL_D = 5, 6, 7
G_VEL_MAX_XY, G_VEL_MAX_UP, G_VEL_MAX_DN = 8, 9, 10
G_TILT_MAX_RAD = 11
G_THR_MIN, G_THR_MAX, G_THR_HOVER = 12, 13, 14
G_ACC_D_ALPHA = 15      # first-order low-pass factor of the acceleration the D term acts on (MPC_VELD_LP)
G_SIZE = 16

# setpoint vector
SP_POS, SP_VEL, SP_YAW, SP_MAX_UP, SP_MAX_DN, SP_MAX_XY = 0, 3, 6, 7, 8, 9
SP_ACC = 10             # 3: acceleration feed-forward, NED m/s^2 (NaN: none)
SP_YAWSPEED = 13        # yaw-rate feed-forward about the world z axis, rad/s (NaN: none)
SP_SIZE = 14


@njit(cache=True)
def velocity_setpoint(pos, sp, g, vel_sp):
    """Position P plus feed-forward, then the speed limits."""
    for i in range(3):
        ff = sp[SP_VEL + i]
        target = sp[SP_POS + i]
        if math.isnan(target) and math.isnan(ff) and not math.isnan(sp[SP_ACC + i]):
            vel_sp[i] = math.nan            # acceleration control on this axis
            continue
        if math.isnan(ff):
            ff = 0.0
        if math.isnan(target):
            vel_sp[i] = ff
        else:
            gain = g[G_XY_P] if i < 2 else g[G_Z_P]
            vel_sp[i] = gain * (target - pos[i]) + ff
    max_xy = g[G_VEL_MAX_XY]
    if not math.isnan(sp[SP_MAX_XY]):
        max_xy = min(max_xy, sp[SP_MAX_XY])
    speed = math.sqrt(vel_sp[0] ** 2 + vel_sp[1] ** 2)
    if speed > max_xy:                      # False for NaN: no limit on acceleration-controlled axes
        vel_sp[0] *= max_xy / speed
        vel_sp[1] *= max_xy / speed
    up = g[G_VEL_MAX_UP]
    if not math.isnan(sp[SP_MAX_UP]):
        up = min(up, sp[SP_MAX_UP])
    dn = g[G_VEL_MAX_DN]
    if not math.isnan(sp[SP_MAX_DN]):
        dn = min(dn, sp[SP_MAX_DN])
    if not math.isnan(vel_sp[2]):
        vel_sp[2] = min(dn, max(-up, vel_sp[2]))


@njit(cache=True)
def _limit_tilt(bz, tilt_max):
    """Rotate the unit vector bz (body z in NED) toward world z so its tilt <= tilt_max."""
    cos_tilt = bz[2]
    if cos_tilt >= math.cos(tilt_max):
        return
    horiz = math.sqrt(bz[0] ** 2 + bz[1] ** 2)
    if horiz < 1e-9:
        bz[0] = 0.0
        bz[1] = 0.0
        bz[2] = 1.0
        return
    s = math.sin(tilt_max)
    bz[0] = bz[0] / horiz * s
    bz[1] = bz[1] / horiz * s
    bz[2] = math.cos(tilt_max)


@njit(cache=True)
def filter_acceleration(accel_est, g, acc_f):
    """acc_f <- the first-order low-pass of the estimated acceleration (factor G_ACC_D_ALPHA)."""
    a = g[G_ACC_D_ALPHA]
    for i in range(3):
        acc_f[i] += a * (accel_est[i] - acc_f[i])


@njit(cache=True)
def velocity_control(vel, accel_est, vel_sp, acc_ff, g, vel_int, dt, acc_sp, thr_sp):
    """Velocity PID (+ feed-forward acc_ff, NED m/s^2) -> acceleration setpoint -> thrust vector
    (normalised, NED); on an axis whose velocity setpoint is NaN (acceleration control) the
    acceleration setpoint is acc_ff alone and the integrator is held. Returns True when the
    collective thrust sits at MPC_THR_MIN."""
    err = np.empty(3)
    for i in range(3):
        if math.isnan(vel_sp[i]):                    # acceleration control: no PID term, no integration
            err[i] = 0.0
            acc_sp[i] = acc_ff[i]
            continue
        err[i] = vel_sp[i] - vel[i]
        gain_p, gain_d = (g[G_XY_VEL_P], g[G_XY_VEL_D]) if i < 2 else (g[G_Z_VEL_P], g[G_Z_VEL_D])
        acc_sp[i] = gain_p * err[i] + vel_int[i] - gain_d * accel_est[i] + acc_ff[i]
    hover = g[G_THR_HOVER]
    # body z (down) direction from the acceleration, gravity decoupled (PX4 MPC_ACC_DECOUPLE)
    bz = np.array([-acc_sp[0], -acc_sp[1], GRAVITY_M_S2])
    n = math.sqrt(bz[0] ** 2 + bz[1] ** 2 + bz[2] ** 2)
    for i in range(3):
        bz[i] /= n
    _limit_tilt(bz, g[G_TILT_MAX_RAD])
    # collective (negative = upward along NED), projected on the tilted axis
    collective = (acc_sp[2] * hover / GRAVITY_M_S2 - hover) / bz[2]
    at_min = collective >= -g[G_THR_MIN]          # asked for no more than the minimum
    collective = min(collective, -g[G_THR_MIN])
    for i in range(3):
        thr_sp[i] = bz[i] * collective
    # vertical saturation
    thr_z = min(-g[G_THR_MIN], max(-g[G_THR_MAX], thr_sp[2]))
    sat_z_up = thr_sp[2] <= -g[G_THR_MAX] and err[2] < 0.0
    sat_z_down = thr_sp[2] >= -g[G_THR_MIN] - 1e-9 and err[2] > 0.0
    at_min = at_min or thr_sp[2] >= -g[G_THR_MIN] - 1e-9
    thr_sp[2] = thr_z
    # horizontal limit: what MPC_THR_MAX leaves
    xy_max = math.sqrt(max(0.0, g[G_THR_MAX] ** 2 - thr_z * thr_z))
    xy = math.sqrt(thr_sp[0] ** 2 + thr_sp[1] ** 2)
    if xy > xy_max:
        thr_sp[0] *= xy_max / xy
        thr_sp[1] *= xy_max / xy
    # integrators with anti-windup
    arw = 2.0 / g[G_XY_VEL_P]
    prod_x = thr_sp[0] * (GRAVITY_M_S2 / hover)
    prod_y = thr_sp[1] * (GRAVITY_M_S2 / hover)
    limited = acc_sp[0] ** 2 + acc_sp[1] ** 2 > prod_x ** 2 + prod_y ** 2
    for i in range(2):
        if math.isnan(vel_sp[i]):
            continue                                 # held under acceleration control
        lost = (acc_sp[i] - (prod_x if i == 0 else prod_y)) if limited else 0.0
        vel_int[i] += g[G_XY_VEL_I] * (err[i] - arw * lost) * dt
    if not (sat_z_up or sat_z_down or math.isnan(vel_sp[2])):
        vel_int[2] += g[G_Z_VEL_I] * err[2] * dt
    vel_int[2] = min(GRAVITY_M_S2, max(-GRAVITY_M_S2, vel_int[2]))
    return at_min
