"""Newton-Euler rigid-body equations in the body frame (numba kernels).

    m (dV/dt + omega x V) = F            V: velocity of the centre of mass, body FRD
    dL/dt + omega x L = M,  L = I omega + h    h: angular momentum of the spinning rotors
    dp/dt = R(q) V,  dq/dt = 1/2 q (x) [0, omega]

so I domega/dt = M - omega x (I omega + h) - dh/dt: the gyroscopic torque -omega x h and the
rotors' reaction to their own speed and tilt changes, -dh/dt (the "inertial counter moment" of
"Structural Design and Non-linear Modeling of a Highly Stable Multi-Rotor Hovercraft", section
2.2.5). The rotor speeds and servo angles are known in closed form over a step (rotors.py), so
h is known exactly at the RK4 stage times; `rigid_body_derivative` gives domega/dt without the
-dh/dt term and `transfer_rotor_momentum` takes the exact change of h from the body's rate
wherever RK4 forms a stage state or the end state. That is RK4 on L with h(t) given, and
hands the body exactly the momentum the rotors gained or lost (integrator.py).

F holds the rotor forces, the in-plane rotor drag (rotor_drag.py), body drag on the
air-relative velocity and gravity; M the rotor moments and the moment of the in-plane rotor
drag about the centre of mass. All vectors are handled as scalars so that the kernels never
allocate.
"""

from __future__ import annotations

import math

from numba import njit

from .jit import JIT
from .air_density import air_density_ratio
from .layout import (B_HOME_ALT_M, B_ROTOR_REACTION_ON, B_DRAG_LIN, B_DRAG_ON, B_DRAG_QUAD, B_GRAVITY, B_INERTIA, B_INV_INERTIA,
                     B_INV_MASS, S_OMEGA, S_POS, S_QUAT, S_VEL, W_FORCE, W_MOMENT, W_MOMENTUM)
from .rotor_drag import inplane_drag_wrench

__all__ = ["JIT", "air_velocity_frd", "body_drag_force", "normalize_quaternion",
           "rigid_body_derivative", "rotation_from_quat", "transfer_rotor_momentum"]


@njit(inline="always", **JIT)
def rotation_from_quat(qw, qx, qy, qz, rot):
    """Fill rot (3x3) with R(q): body FRD -> NED, for a unit quaternion [w, x, y, z]."""
    rot[0, 0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    rot[0, 1] = 2.0 * (qx * qy - qw * qz)
    rot[0, 2] = 2.0 * (qx * qz + qw * qy)
    rot[1, 0] = 2.0 * (qx * qy + qw * qz)
    rot[1, 1] = 1.0 - 2.0 * (qx * qx + qz * qz)
    rot[1, 2] = 2.0 * (qy * qz - qw * qx)
    rot[2, 0] = 2.0 * (qx * qz - qw * qy)
    rot[2, 1] = 2.0 * (qy * qz + qw * qx)
    rot[2, 2] = 1.0 - 2.0 * (qx * qx + qy * qy)


@njit(**JIT)
def normalize_quaternion(state):
    """Renormalise q in place (done once per step, after RK4)."""
    qw = state[S_QUAT]
    qx = state[S_QUAT + 1]
    qy = state[S_QUAT + 2]
    qz = state[S_QUAT + 3]
    inv_norm = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    state[S_QUAT] = qw * inv_norm
    state[S_QUAT + 1] = qx * inv_norm
    state[S_QUAT + 2] = qy * inv_norm
    state[S_QUAT + 3] = qz * inv_norm


@njit(inline="always", **JIT)
def air_velocity_frd(rot, vx, vy, vz, wind_ned):
    """(ax, ay, az): air-relative velocity of the centre of mass, va = V - R^T wind (FRD, m/s)."""
    return (vx - (rot[0, 0] * wind_ned[0] + rot[1, 0] * wind_ned[1] + rot[2, 0] * wind_ned[2]),
            vy - (rot[0, 1] * wind_ned[0] + rot[1, 1] * wind_ned[1] + rot[2, 1] * wind_ned[2]),
            vz - (rot[0, 2] * wind_ned[0] + rot[1, 2] * wind_ned[1] + rot[2, 2] * wind_ned[2]))


@njit(**JIT)
def body_drag_force(body, rot, vx, vy, vz, down_m, wind_ned, force):
    """Drag on the air-relative body velocity: F = -D_lin va - (rho / rho0) |va| D_quad va
    (FRD, N); D_quad is the airframe's figure at ISA sea level, rho the ISA density at the
    body's altitude (home altitude - down_m, air_density.py)."""
    if body[B_DRAG_ON] == 0.0:
        force[0] = 0.0
        force[1] = 0.0
        force[2] = 0.0
        return
    ax, ay, az = air_velocity_frd(rot, vx, vy, vz, wind_ned)
    q = math.sqrt(ax * ax + ay * ay + az * az) * air_density_ratio(body[B_HOME_ALT_M] - down_m)
    force[0] = -(body[B_DRAG_LIN] + q * body[B_DRAG_QUAD]) * ax
    force[1] = -(body[B_DRAG_LIN + 1] + q * body[B_DRAG_QUAD + 1]) * ay
    force[2] = -(body[B_DRAG_LIN + 2] + q * body[B_DRAG_QUAD + 2]) * az


@njit(**JIT)
def rigid_body_derivative(x, body, wrench, wind_ned, rot, drag, dxdt):
    """dxdt = f(x) for the 13 rigid-body states; wrench is the rotor row for this stage time.

    Returns the specific force (fx, fy, fz) at x (FRD, m/s^2: rotor force, in-plane rotor
    drag and body drag over the mass, the ground excepted), which the IMU integrates.
    rot (3x3) and drag (3,) are scratch arrays.
    """
    qw = x[S_QUAT]
    qx = x[S_QUAT + 1]
    qy = x[S_QUAT + 2]
    qz = x[S_QUAT + 3]
    vx = x[S_VEL]
    vy = x[S_VEL + 1]
    vz = x[S_VEL + 2]
    wx = x[S_OMEGA]
    wy = x[S_OMEGA + 1]
    wz = x[S_OMEGA + 2]
    rotation_from_quat(qw, qx, qy, qz, rot)

    # position: dp/dt = R V (NED)
    dxdt[S_POS] = rot[0, 0] * vx + rot[0, 1] * vy + rot[0, 2] * vz
    dxdt[S_POS + 1] = rot[1, 0] * vx + rot[1, 1] * vy + rot[1, 2] * vz
    dxdt[S_POS + 2] = rot[2, 0] * vx + rot[2, 1] * vy + rot[2, 2] * vz

    # velocity: dV/dt = F/m + R^T g_ned - omega x V
    body_drag_force(body, rot, vx, vy, vz, x[S_POS + 2], wind_ned, drag)
    ax, ay, az = air_velocity_frd(rot, vx, vy, vz, wind_ned)
    rfx, rfy, rfz, rmx, rmy, rmz = inplane_drag_wrench(wrench, ax, ay, az, wx, wy, wz)
    inv_m = body[B_INV_MASS]
    g = body[B_GRAVITY]
    sfx = (wrench[W_FORCE] + rfx + drag[0]) * inv_m
    sfy = (wrench[W_FORCE + 1] + rfy + drag[1]) * inv_m
    sfz = (wrench[W_FORCE + 2] + rfz + drag[2]) * inv_m
    dxdt[S_VEL] = sfx + g * rot[2, 0] - (wy * vz - wz * vy)
    dxdt[S_VEL + 1] = sfy + g * rot[2, 1] - (wz * vx - wx * vz)
    dxdt[S_VEL + 2] = sfz + g * rot[2, 2] - (wx * vy - wy * vx)

    # attitude: dq/dt = 1/2 q (x) [0, omega]
    dxdt[S_QUAT] = -0.5 * (qx * wx + qy * wy + qz * wz)
    dxdt[S_QUAT + 1] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dxdt[S_QUAT + 2] = 0.5 * (qw * wy + qz * wx - qx * wz)
    dxdt[S_QUAT + 3] = 0.5 * (qw * wz + qx * wy - qy * wx)

    # rates: I domega/dt = M - omega x (I omega + h); the -dh/dt part: transfer_rotor_momentum
    inertia = B_INERTIA
    lx = body[inertia] * wx + body[inertia + 1] * wy + body[inertia + 2] * wz + wrench[W_MOMENTUM]
    ly = body[inertia + 3] * wx + body[inertia + 4] * wy + body[inertia + 5] * wz \
        + wrench[W_MOMENTUM + 1]
    lz = body[inertia + 6] * wx + body[inertia + 7] * wy + body[inertia + 8] * wz \
        + wrench[W_MOMENTUM + 2]
    tx = wrench[W_MOMENT] + rmx - (wy * lz - wz * ly)
    ty = wrench[W_MOMENT + 1] + rmy - (wz * lx - wx * lz)
    tz = wrench[W_MOMENT + 2] + rmz - (wx * ly - wy * lx)
    inv = B_INV_INERTIA
    dxdt[S_OMEGA] = body[inv] * tx + body[inv + 1] * ty + body[inv + 2] * tz
    dxdt[S_OMEGA + 1] = body[inv + 3] * tx + body[inv + 4] * ty + body[inv + 5] * tz
    dxdt[S_OMEGA + 2] = body[inv + 6] * tx + body[inv + 7] * ty + body[inv + 8] * tz
    return sfx, sfy, sfz


@njit(inline="always", **JIT)
def transfer_rotor_momentum(x, body, wrench_from, wrench_to):
    """x's body rate takes the rotors' momentum change: omega -= I^-1 (h_to - h_from) (FRD,
    rad/s), with h the W_MOMENTUM of two stage rows (N m s). Total L = I omega + h is kept.
    Nothing unless body[B_ROTOR_REACTION_ON] (PhysicsParams.rotor_reaction)."""
    if body[B_ROTOR_REACTION_ON] == 0.0:
        return
    dhx = wrench_to[W_MOMENTUM] - wrench_from[W_MOMENTUM]
    dhy = wrench_to[W_MOMENTUM + 1] - wrench_from[W_MOMENTUM + 1]
    dhz = wrench_to[W_MOMENTUM + 2] - wrench_from[W_MOMENTUM + 2]
    inv = B_INV_INERTIA
    x[S_OMEGA] -= body[inv] * dhx + body[inv + 1] * dhy + body[inv + 2] * dhz
    x[S_OMEGA + 1] -= body[inv + 3] * dhx + body[inv + 4] * dhy + body[inv + 5] * dhz
    x[S_OMEGA + 2] -= body[inv + 6] * dhx + body[inv + 7] * dhy + body[inv + 8] * dhz
