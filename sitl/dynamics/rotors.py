"""Rotor and servo kernels: exact first-order motor lag, rate-limited tilt servos, rotor wrench.

Over one step the commands are held, so the rotor speed follows the lag in closed form,
    w(t) = w_cmd + (w0 - w_cmd) exp(-t / tau)      (tau_up if w_cmd > w0, else tau_down)
and a servo slews towards its (clamped) command at its rate limit,
    a(t) = a0 + clamp(a_cmd - a0, -rate t, +rate t).
Both are evaluated exactly at the RK4 stage times t = 0, dt/2, dt, so the rigid-body RK4 sees
the true rotor wrench at each stage, and the end values become the new rotor/servo state.

Rotor i (docs/architecture.md): thrust kF w^2 along its axis, drag torque -spin kM w^2 axis,
angular momentum spin J w axis (its gyroscopic torque and its change's reaction on the body:
rigid_body.py), in-plane drag -c w P v_hub at its hub (rotor_drag.py). A servo turns the axis
about its tilt axis (Rodrigues).
"""

from __future__ import annotations

import math

from numba import njit

from .layout import (N_DRAG_MATRIX, N_RIGID, N_STAGES, N_WRENCH, R_AXIS, R_DRAG_UNIT, R_INERTIA,
                     R_INPLANE_DRAG, R_KF, R_KM, R_POS, R_SERVO, R_SPIN, R_TAU_DOWN, R_TAU_UP,
                     R_W_MAX, V_AXIS, V_MAX, V_MIN, V_RATE, W_DRAG_ACTIVE, W_DRAG_F_VEL, W_FORCE,
                     W_MOMENT, W_MOMENTUM)
from .rigid_body import JIT
from .rotor_drag import accumulate_inplane_drag

STAGE_FRACTIONS = (0.0, 0.5, 1.0)  # stage times as fractions of dt


@njit(**JIT)
def clamp(value, low, high):
    if value < low:
        return low
    if value > high:
        return high
    return value


@njit(**JIT)
def servo_angle_at(servos, j, angle0, cmd_rad, t_s):
    """Angle of servo j after t_s of slewing from angle0 towards its clamped command."""
    target = clamp(cmd_rad, servos[j, V_MIN], servos[j, V_MAX])
    max_move = servos[j, V_RATE] * t_s
    return angle0 + clamp(target - angle0, -max_move, max_move)


@njit(**JIT)
def rotor_speed_at(rotors, i, w0, cmd_rad_s, t_s):
    """Speed of rotor i after t_s of first-order lag from w0 towards its clamped command."""
    target = clamp(cmd_rad_s, 0.0, rotors[i, R_W_MAX])
    tau = rotors[i, R_TAU_UP] if target > w0 else rotors[i, R_TAU_DOWN]
    return target + (w0 - target) * math.exp(-t_s / tau)


@njit(**JIT)
def stage_rotor_wrenches(state, rotors, servos, w_cmd, servo_cmd, dt, gyro_on, drag_on, wrench):
    """Fill wrench[stage] with the summed rotor force, moment, momentum and in-plane drag
    matrices (layout.py W_DRAG_*, zero unless drag_on) at each stage time. The drag block of
    a row is all zero whenever its W_DRAG_ACTIVE flag is (Vehicle starts it zeroed)."""
    n_rotors = rotors.shape[0]
    servo_base = N_RIGID + n_rotors
    for s in range(N_STAGES):
        for k in range(W_DRAG_F_VEL):
            wrench[s, k] = 0.0
        if wrench[s, W_DRAG_ACTIVE] != 0.0:  # else the drag block is still all zero
            for k in range(W_DRAG_F_VEL, N_WRENCH):
                wrench[s, k] = 0.0
    for i in range(n_rotors):
        ax0 = rotors[i, R_AXIS]
        ay0 = rotors[i, R_AXIS + 1]
        az0 = rotors[i, R_AXIS + 2]
        px = rotors[i, R_POS]
        py = rotors[i, R_POS + 1]
        pz = rotors[i, R_POS + 2]
        spin = rotors[i, R_SPIN]
        kf = rotors[i, R_KF]
        km = rotors[i, R_KM]
        j_rotor = rotors[i, R_INERTIA] * gyro_on
        c_drag = rotors[i, R_INPLANE_DRAG] * drag_on
        servo = int(rotors[i, R_SERVO])
        w0 = state[N_RIGID + i]
        for s in range(N_STAGES):
            t_s = STAGE_FRACTIONS[s] * dt
            w = rotor_speed_at(rotors, i, w0, w_cmd[i], t_s)
            ax = ax0
            ay = ay0
            az = az0
            if servo >= 0:
                angle = servo_angle_at(servos, servo, state[servo_base + servo], servo_cmd[servo],
                                       t_s)
                kx = servos[servo, V_AXIS]
                ky = servos[servo, V_AXIS + 1]
                kz = servos[servo, V_AXIS + 2]
                c = math.cos(angle)
                sn = math.sin(angle)
                kdota = (kx * ax0 + ky * ay0 + kz * az0) * (1.0 - c)
                ax = ax0 * c + (ky * az0 - kz * ay0) * sn + kx * kdota
                ay = ay0 * c + (kz * ax0 - kx * az0) * sn + ky * kdota
                az = az0 * c + (kx * ay0 - ky * ax0) * sn + kz * kdota
            thrust = kf * w * w
            drag_torque = -spin * km * w * w
            fx = thrust * ax
            fy = thrust * ay
            fz = thrust * az
            wrench[s, W_FORCE] += fx
            wrench[s, W_FORCE + 1] += fy
            wrench[s, W_FORCE + 2] += fz
            wrench[s, W_MOMENT] += py * fz - pz * fy + drag_torque * ax
            wrench[s, W_MOMENT + 1] += pz * fx - px * fz + drag_torque * ay
            wrench[s, W_MOMENT + 2] += px * fy - py * fx + drag_torque * az
            momentum = spin * j_rotor * w
            wrench[s, W_MOMENTUM] += momentum * ax
            wrench[s, W_MOMENTUM + 1] += momentum * ay
            wrench[s, W_MOMENTUM + 2] += momentum * az
            k_drag = c_drag * abs(w)  # N/(m/s)
            if k_drag != 0.0:
                wrench[s, W_DRAG_ACTIVE] = 1.0
                if servo >= 0:  # the axis turns: build its matrices at this stage's angle
                    accumulate_inplane_drag(wrench[s], k_drag, ax, ay, az, px, py, pz)
                else:  # fixed axis: k times the rotor's unit matrices
                    for j in range(N_DRAG_MATRIX):
                        wrench[s, W_DRAG_F_VEL + j] += k_drag * rotors[i, R_DRAG_UNIT + j]


@njit(**JIT)
def advance_actuators(state, rotors, servos, w_cmd, servo_cmd, dt):
    """Move rotor speeds and servo angles to their exact values at the end of the step."""
    n_rotors = rotors.shape[0]
    for i in range(n_rotors):
        state[N_RIGID + i] = rotor_speed_at(rotors, i, state[N_RIGID + i], w_cmd[i], dt)
    base = N_RIGID + n_rotors
    for j in range(servos.shape[0]):
        state[base + j] = servo_angle_at(servos, j, state[base + j], servo_cmd[j], dt)
