"""One physics step as a recipe of named kernels, and n steps in one call.

    check inputs -> rotor wrench at the RK4 stage times -> RK4 of the rigid body
    -> exact motor lag and servo slew -> ground contact -> renormalise q -> outputs
    (end-of-step specific force; means of the specific force and body rate over the call)

Everything runs in numba on flat float64 arrays (layout.py) with caller-owned scratch, so a
step allocates nothing. The state is restored if a step would produce a non-finite value.
"""

from __future__ import annotations

import math

from numba import njit

from .contact import ground_is_near, resolve_ground_contact
from .layout import (B_DRAG_ON, B_GROUND_ON, B_GYRO_ON, B_INV_MASS, ERR_BAD_DT,
                     ERR_NONFINITE_INPUT, ERR_NONFINITE_STATE, ERR_SHAPE_SERVO_CMD,
                     ERR_SHAPE_W_CMD, ERR_SHAPE_WIND, N_RIGID, N_STAGES, O_CONTACT_IMPULSE,
                     O_MEAN_OMEGA, O_MEAN_SPECIFIC_FORCE, O_ON_GROUND, O_SPECIFIC_FORCE, OK,
                     S_OMEGA, S_POS, S_QUAT, S_VEL, W_FORCE)
from .rigid_body import (JIT, air_velocity_frd, body_drag_force, normalize_quaternion,
                         rigid_body_derivative, rotation_from_quat, transfer_rotor_momentum)
from .rotor_drag import inplane_drag_wrench
from .rotors import advance_actuators, stage_rotor_wrenches

MAX_DT_S = 0.02  # s: largest accepted step (RK4 and the contact projection are tuned for ~1 ms)

# rows of the RK4 scratch array
K1, K2, K3, K4, X_TMP = 0, 1, 2, 3, 4
N_RK_ROWS = 5


@njit(**JIT)
def check_inputs(state, rotors, servos, w_cmd, servo_cmd, wind_ned, dt):
    if w_cmd.shape[0] != rotors.shape[0]:
        return ERR_SHAPE_W_CMD
    if servo_cmd.shape[0] != servos.shape[0]:
        return ERR_SHAPE_SERVO_CMD
    if wind_ned.shape[0] != 3:
        return ERR_SHAPE_WIND
    if not (dt > 0.0 and dt <= MAX_DT_S):
        return ERR_BAD_DT
    for i in range(w_cmd.shape[0]):
        if not math.isfinite(w_cmd[i]):
            return ERR_NONFINITE_INPUT
    for j in range(servo_cmd.shape[0]):
        if not math.isfinite(servo_cmd[j]):
            return ERR_NONFINITE_INPUT
    for a in range(3):
        if not math.isfinite(wind_ned[a]):
            return ERR_NONFINITE_INPUT
    return OK


@njit(**JIT)
def rk4_rigid_body(state, body, wrench, wind_ned, dt, rk, rot, drag):
    """Classic fourth-order Runge-Kutta over the 13 rigid-body states, in place.

    The rate is advanced as the total angular momentum L = I omega + h would be: each stage
    state and the end state take the exact rotor momentum change since the step's start
    (wrench rows 0, 1, 2 hold h at t, t + dt/2, t + dt), so the rotors' reaction -dh/dt
    reaches the body in full, whatever the quadrature would make of dh/dt (rigid_body.py).

    Returns the integrals over the step of the specific force (FRD, m/s) and of the body rate
    (FRD, rad), by the same quadrature (weights dt/6, dt/3, dt/3, dt/6 on the four stages):
    what an IMU's delta-velocity and delta-angle accumulate, the ground excepted.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    third = dt / 3.0
    fx, fy, fz = rigid_body_derivative(state, body, wrench[0], wind_ned, rot, drag, rk[K1])
    dvx = sixth * fx
    dvy = sixth * fy
    dvz = sixth * fz
    dax = sixth * state[S_OMEGA]
    day = sixth * state[S_OMEGA + 1]
    daz = sixth * state[S_OMEGA + 2]
    for k in range(N_RIGID):
        rk[X_TMP, k] = state[k] + half * rk[K1, k]
    transfer_rotor_momentum(rk[X_TMP], body, wrench[0], wrench[1])
    fx, fy, fz = rigid_body_derivative(rk[X_TMP], body, wrench[1], wind_ned, rot, drag, rk[K2])
    dvx += third * fx
    dvy += third * fy
    dvz += third * fz
    dax += third * rk[X_TMP, S_OMEGA]
    day += third * rk[X_TMP, S_OMEGA + 1]
    daz += third * rk[X_TMP, S_OMEGA + 2]
    for k in range(N_RIGID):
        rk[X_TMP, k] = state[k] + half * rk[K2, k]
    transfer_rotor_momentum(rk[X_TMP], body, wrench[0], wrench[1])
    fx, fy, fz = rigid_body_derivative(rk[X_TMP], body, wrench[1], wind_ned, rot, drag, rk[K3])
    dvx += third * fx
    dvy += third * fy
    dvz += third * fz
    dax += third * rk[X_TMP, S_OMEGA]
    day += third * rk[X_TMP, S_OMEGA + 1]
    daz += third * rk[X_TMP, S_OMEGA + 2]
    for k in range(N_RIGID):
        rk[X_TMP, k] = state[k] + dt * rk[K3, k]
    transfer_rotor_momentum(rk[X_TMP], body, wrench[0], wrench[2])
    fx, fy, fz = rigid_body_derivative(rk[X_TMP], body, wrench[2], wind_ned, rot, drag, rk[K4])
    dvx += sixth * fx
    dvy += sixth * fy
    dvz += sixth * fz
    dax += sixth * rk[X_TMP, S_OMEGA]
    day += sixth * rk[X_TMP, S_OMEGA + 1]
    daz += sixth * rk[X_TMP, S_OMEGA + 2]
    for k in range(N_RIGID):
        state[k] += sixth * (rk[K1, k] + 2.0 * rk[K2, k] + 2.0 * rk[K3, k] + rk[K4, k])
    transfer_rotor_momentum(state, body, wrench[0], wrench[2])
    return dvx, dvy, dvz, dax, day, daz


@njit(**JIT)
def write_outputs(state, body, wrench_end, wind_ned, impulse, loaded, dt, rot, drag, out):
    """Specific force (FRD) = (rotor thrust + in-plane rotor drag + body drag
    + ground impulse / dt) / m at the end of the step. Returns the ground impulse over the
    mass in FRD (m/s): the ground's share of the step's delta-velocity."""
    rotation_from_quat(state[S_QUAT], state[S_QUAT + 1], state[S_QUAT + 2], state[S_QUAT + 3],
                       rot)
    vx = state[S_VEL]
    vy = state[S_VEL + 1]
    vz = state[S_VEL + 2]
    body_drag_force(body, rot, vx, vy, vz, state[S_POS + 2], wind_ned, drag)
    ax, ay, az = air_velocity_frd(rot, vx, vy, vz, wind_ned)
    rfx, rfy, rfz, _, _, _ = inplane_drag_wrench(wrench_end, ax, ay, az, state[S_OMEGA],
                                                 state[S_OMEGA + 1], state[S_OMEGA + 2])
    drag[0] += rfx
    drag[1] += rfy
    drag[2] += rfz
    inv_m = body[B_INV_MASS]
    for a in range(3):
        ground_frd = (rot[0, a] * impulse[0] + rot[1, a] * impulse[1]
                      + rot[2, a] * impulse[2]) / dt
        out[O_SPECIFIC_FORCE + a] = (wrench_end[W_FORCE + a] + drag[a] + ground_frd) * inv_m
        out[O_CONTACT_IMPULSE + a] = impulse[a]
    out[O_ON_GROUND] = 1.0 if loaded else 0.0
    return ((rot[0, 0] * impulse[0] + rot[1, 0] * impulse[1] + rot[2, 0] * impulse[2]) * inv_m,
            (rot[0, 1] * impulse[0] + rot[1, 1] * impulse[1] + rot[2, 1] * impulse[2]) * inv_m,
            (rot[0, 2] * impulse[0] + rot[1, 2] * impulse[1] + rot[2, 2] * impulse[2]) * inv_m)


@njit(**JIT)
def write_means(dvx, dvy, dvz, dax, day, daz, duration_s, out):
    """out[O_MEAN_*] = delta-velocity and delta-angle over duration_s, divided by it (none if 0)."""
    if duration_s <= 0.0:
        return
    inv = 1.0 / duration_s
    out[O_MEAN_SPECIFIC_FORCE] = dvx * inv
    out[O_MEAN_SPECIFIC_FORCE + 1] = dvy * inv
    out[O_MEAN_SPECIFIC_FORCE + 2] = dvz * inv
    out[O_MEAN_OMEGA] = dax * inv
    out[O_MEAN_OMEGA + 1] = day * inv
    out[O_MEAN_OMEGA + 2] = daz * inv


@njit(**JIT)
def step_vehicle(state, body, rotors, servos, contacts, lam, w_cmd, servo_cmd, wind_ned, dt,
                 n_steps, wrench, rk, geom, mat3, vec3, backup, out):
    """Advance the state by n_steps steps of dt seconds with held commands; returns a status.

    Besides the end-of-step outputs, out holds the mean specific force and the mean body rate
    over the steps of this call (O_MEAN_*): the delta-velocity and delta-angle of an IMU over
    that time, divided by it. The ground's impulse counts in full in the step it acts, so an
    impact shorter than the call still shows; the rate jump it causes is taken as spread evenly
    over its step, as the contact's attitude correction takes it.

    Scratch: wrench (3, N_WRENCH), rk (5, 13), geom (k, 6), mat3 (2, 3, 3), vec3 (6, 3),
    backup (len(state) + 3 k). On a non-finite result the state and contact memory are restored
    to their values before the failing step and ERR_NONFINITE_STATE is returned; the means then
    cover the steps done before it (none: left as they were).
    """
    status = check_inputs(state, rotors, servos, w_cmd, servo_cmd, wind_ned, dt)
    if status != OK:
        return status
    n_state = state.shape[0]
    n_points = lam.shape[0]
    gyro_on = body[B_GYRO_ON]
    drag_on = body[B_DRAG_ON]
    ground_on = body[B_GROUND_ON] != 0.0
    rot = mat3[0]
    inv_iw = mat3[1]
    drag = vec3[0]
    impulse = vec3[1]
    vel4 = vec3[2:6]
    half_dt = 0.5 * dt
    dvx = 0.0  # delta-velocity of the specific force over the call, FRD, m/s
    dvy = 0.0
    dvz = 0.0
    dax = 0.0  # delta-angle (integral of the body rate) over the call, FRD, rad
    day = 0.0
    daz = 0.0
    done = 0
    for _ in range(n_steps):
        for k in range(n_state):
            backup[k] = state[k]
        for i in range(n_points):
            for c in range(3):
                backup[n_state + 3 * i + c] = lam[i, c]
        stage_rotor_wrenches(state, rotors, servos, w_cmd, servo_cmd, dt, gyro_on, drag_on,
                             wrench)
        sx, sy, sz, ox, oy, oz = rk4_rigid_body(state, body, wrench, wind_ned, dt, rk, rot, drag)
        advance_actuators(state, rotors, servos, w_cmd, servo_cmd, dt)
        normalize_quaternion(state)
        loaded = False
        impulse[0] = 0.0
        impulse[1] = 0.0
        impulse[2] = 0.0
        if ground_on and ground_is_near(state, body):
            wx0 = state[S_OMEGA]
            wy0 = state[S_OMEGA + 1]
            wz0 = state[S_OMEGA + 2]
            loaded = resolve_ground_contact(state, body, contacts, lam, geom, dt, rot, inv_iw,
                                            vel4, impulse)
            ox += half_dt * (state[S_OMEGA] - wx0)
            oy += half_dt * (state[S_OMEGA + 1] - wy0)
            oz += half_dt * (state[S_OMEGA + 2] - wz0)
        finite = True
        for k in range(n_state):
            if not math.isfinite(state[k]):
                finite = False
        if not finite:
            for k in range(n_state):
                state[k] = backup[k]
            for i in range(n_points):
                for c in range(3):
                    lam[i, c] = backup[n_state + 3 * i + c]
            write_means(dvx, dvy, dvz, dax, day, daz, done * dt, out)
            return ERR_NONFINITE_STATE
        gx, gy, gz = write_outputs(state, body, wrench[N_STAGES - 1], wind_ned, impulse, loaded,
                                   dt, rot, drag, out)
        dvx += sx + gx
        dvy += sy + gy
        dvz += sz + gz
        dax += ox
        day += oy
        daz += oz
        done += 1
    write_means(dvx, dvy, dvz, dax, day, daz, done * dt, out)
    return OK
