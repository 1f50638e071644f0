"""Ground contact as a velocity constraint plus position projection (numba kernel).

The ground is the plane z = 0 NED. After each RK4 step, every airframe contact point that is
on or below the ground (or within CONTACT_SLOP_M of it) gets the constraints

    normal:   u_n >= 0              (u_n: upward velocity of the point: it may not move down)
    friction: |lambda_t| <= mu lambda_n   (Coulomb cone, the point does not slide while it holds)

solved for impulses by projected Gauss-Seidel with warm starting from the previous step's
impulses (so a vehicle at rest carries its weight from the first iteration). Restitution is
zero: a landing never bounces. Any remaining penetration is then removed by lifting the body
(position projection), so no point ever ends a step below the ground. The summed impulse is the
ground reaction, reported so the specific force includes it (at rest: (0, 0, -g) FRD; exactly
with body drag off, within ~3e-6 m/s^2 with it on, since RK4 sees the body start to fall and
feel drag within the step before the contact stops it).

This avoids a stiff penalty spring, which at a 1 ms step would either sink, chatter or bounce.
Since RK4 moved the body with the unconstrained velocity, position and attitude are then
corrected by dt/2 times the velocity change (the impulse taken as a constant force over the
step), so a body held by friction does not creep. Known residuals, both of order dt^3 per
step from forces that change within the step as the unconstrained body starts to move: with
strongly unequal rotor speeds on the ground, the gyroscopic coupling tilts the body by about
1e-7 rad/s, which the slop bounds at CONTACT_SLOP_M over the contact-point spacing; and the
in-plane rotor drag, damping that start within the step, lets a held yaw torque creep the yaw
by about 3e-8 rad/s (quad_x, two rotors at 400 rad/s: 0.05 N m; 4x less at half the step),
which nothing bounds but stays below 1e-4 rad per hour. Likewise (PhysicsParams.rotor_reaction)
a rotor's reaction to its own spin-up, J dw/dt, strongest at the start of each step, leaves dt^2 / 12 times the angular
acceleration it would give the free body once per speed change (quad_x, two rotors 0 -> 400
rad/s on the ground: 4.6e-6 rad of yaw; 4x less at half the step).
"""

from __future__ import annotations

import math

from numba import njit

from .layout import (B_CONTACT_RADIUS, B_FRICTION, B_INV_INERTIA, B_INV_MASS, S_OMEGA, S_POS,
                     S_QUAT, S_VEL)
from .rigid_body import JIT, rotation_from_quat

# m: points at most this high above the ground count as touching it. Without it a body resting
# on several coplanar points rocks between them at the micrometre level (each edge in turn
# lifting by rounding) and walks in yaw; within the slop it simply stays put. It is also the
# largest height error of a body at rest (a level landing still rests exactly on z = 0).
CONTACT_SLOP_M = 1e-4
PGS_MAX_ITERATIONS = 40  # projected Gauss-Seidel sweeps over the contact points
PGS_TOLERANCE_N_S = 1e-13  # N s: stop when no impulse changes by more than this in a sweep


@njit(**JIT)
def ground_is_near(state, body):
    """Cheap test: can any contact point touch z = 0?"""
    return state[S_POS + 2] + body[B_CONTACT_RADIUS] > -CONTACT_SLOP_M


@njit(**JIT)
def _world_inverse_inertia(body, rot, out):
    """out = R I^-1 R^T (3x3)."""
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for c in range(3):
                for d in range(3):
                    acc += rot[a, c] * body[B_INV_INERTIA + 3 * c + d] * rot[b, d]
            out[a, b] = acc


@njit(**JIT)
def _apply_impulse(vel, omg, inv_m, inv_iw, rx, ry, rz, jx, jy, jz):
    """Apply impulse j (NED) at offset r (NED) from the centre of mass to vel and omega (NED)."""
    vel[0] += jx * inv_m
    vel[1] += jy * inv_m
    vel[2] += jz * inv_m
    tx = ry * jz - rz * jy
    ty = rz * jx - rx * jz
    tz = rx * jy - ry * jx
    omg[0] += inv_iw[0, 0] * tx + inv_iw[0, 1] * ty + inv_iw[0, 2] * tz
    omg[1] += inv_iw[1, 0] * tx + inv_iw[1, 1] * ty + inv_iw[1, 2] * tz
    omg[2] += inv_iw[2, 0] * tx + inv_iw[2, 1] * ty + inv_iw[2, 2] * tz


@njit(**JIT)
def _effective_inverse_mass(inv_m, inv_iw, rx, ry, rz, dx, dy, dz):
    """1/m + (r x d) . Iw^-1 (r x d): inverse mass seen by an impulse along d at r."""
    cx = ry * dz - rz * dy
    cy = rz * dx - rx * dz
    cz = rx * dy - ry * dx
    ix = inv_iw[0, 0] * cx + inv_iw[0, 1] * cy + inv_iw[0, 2] * cz
    iy = inv_iw[1, 0] * cx + inv_iw[1, 1] * cy + inv_iw[1, 2] * cz
    iz = inv_iw[2, 0] * cx + inv_iw[2, 1] * cy + inv_iw[2, 2] * cz
    return inv_m + cx * ix + cy * iy + cz * iz


@njit(**JIT)
def _rotate_attitude_in_world(state, rx, ry, rz):
    """q <- exp(r / 2) (x) q for a small rotation vector r (rad) in NED, then renormalise."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle == 0.0:
        return
    half = 0.5 * angle
    c = math.cos(half)
    k = math.sin(half) / angle
    dw = c
    dx = k * rx
    dy = k * ry
    dz = k * rz
    qw = state[S_QUAT]
    qx = state[S_QUAT + 1]
    qy = state[S_QUAT + 2]
    qz = state[S_QUAT + 3]
    nw = dw * qw - dx * qx - dy * qy - dz * qz
    nx = dw * qx + dx * qw + dy * qz - dz * qy
    ny = dw * qy - dx * qz + dy * qw + dz * qx
    nz = dw * qz + dx * qy - dy * qx + dz * qw
    inv_norm = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    state[S_QUAT] = nw * inv_norm
    state[S_QUAT + 1] = nx * inv_norm
    state[S_QUAT + 2] = ny * inv_norm
    state[S_QUAT + 3] = nz * inv_norm


@njit(**JIT)
def resolve_ground_contact(state, body, contacts, lam, geom, dt, rot, inv_iw, vel3, impulse):
    """Constrain the end-of-step state against the ground; returns True if load was carried.

    lam (k, 3): accumulated impulses [normal, north, east] per contact point, kept between steps
    for warm starting. geom (k, 6): scratch for [r_ned (3), gap, k_normal, k_tangent].
    impulse (3,): total ground impulse on the body over the step, NED, N s.
    vel3 (4, 3): scratch for the NED velocity and rate, before and after the solve.
    """
    vel = vel3[0]
    omg = vel3[1]
    vel0 = vel3[2]
    omg0 = vel3[3]
    impulse[0] = 0.0
    impulse[1] = 0.0
    impulse[2] = 0.0
    n_points = contacts.shape[0]
    rotation_from_quat(state[S_QUAT], state[S_QUAT + 1], state[S_QUAT + 2], state[S_QUAT + 3], rot)
    pz = state[S_POS + 2]
    any_near = False
    for i in range(n_points):
        cx = contacts[i, 0]
        cy = contacts[i, 1]
        cz = contacts[i, 2]
        geom[i, 0] = rot[0, 0] * cx + rot[0, 1] * cy + rot[0, 2] * cz
        geom[i, 1] = rot[1, 0] * cx + rot[1, 1] * cy + rot[1, 2] * cz
        geom[i, 2] = rot[2, 0] * cx + rot[2, 1] * cy + rot[2, 2] * cz
        gap = -(pz + geom[i, 2])  # height of the point above the ground, m
        geom[i, 3] = gap
        if gap < CONTACT_SLOP_M:
            any_near = True
        else:
            lam[i, 0] = 0.0
            lam[i, 1] = 0.0
            lam[i, 2] = 0.0
    if not any_near:
        return False

    inv_m = body[B_INV_MASS]
    mu = body[B_FRICTION]
    _world_inverse_inertia(body, rot, inv_iw)
    # velocities in NED: v = R V, omega_ned = R omega
    for a in range(3):
        vel[a] = rot[a, 0] * state[S_VEL] + rot[a, 1] * state[S_VEL + 1] \
            + rot[a, 2] * state[S_VEL + 2]
        omg[a] = rot[a, 0] * state[S_OMEGA] + rot[a, 1] * state[S_OMEGA + 1] \
            + rot[a, 2] * state[S_OMEGA + 2]

    for a in range(3):
        vel0[a] = vel[a]
        omg0[a] = omg[a]

    # effective masses and warm start
    for i in range(n_points):
        if geom[i, 3] >= CONTACT_SLOP_M:
            continue
        rx = geom[i, 0]
        ry = geom[i, 1]
        rz = geom[i, 2]
        geom[i, 4] = 1.0 / _effective_inverse_mass(inv_m, inv_iw, rx, ry, rz, 0.0, 0.0, -1.0)
        k_north = _effective_inverse_mass(inv_m, inv_iw, rx, ry, rz, 1.0, 0.0, 0.0)
        k_east = _effective_inverse_mass(inv_m, inv_iw, rx, ry, rz, 0.0, 1.0, 0.0)
        geom[i, 5] = 1.0 / max(k_north, k_east)  # conservative common tangent mass
        _apply_impulse(vel, omg, inv_m, inv_iw, rx, ry, rz, lam[i, 1], lam[i, 2], -lam[i, 0])

    # projected Gauss-Seidel sweeps
    for _ in range(PGS_MAX_ITERATIONS):
        largest_change = 0.0
        for i in range(n_points):
            if geom[i, 3] >= CONTACT_SLOP_M:
                continue
            rx = geom[i, 0]
            ry = geom[i, 1]
            rz = geom[i, 2]
            # velocity of the point, NED
            ux = vel[0] + omg[1] * rz - omg[2] * ry
            uy = vel[1] + omg[2] * rx - omg[0] * rz
            uz = vel[2] + omg[0] * ry - omg[1] * rx
            # normal (up = -z NED): upward speed of the point >= 0
            upward = -uz
            old = lam[i, 0]
            new = max(old - upward * geom[i, 4], 0.0)
            delta = new - old
            lam[i, 0] = new
            if delta != 0.0:
                _apply_impulse(vel, omg, inv_m, inv_iw, rx, ry, rz, 0.0, 0.0, -delta)
                ux = vel[0] + omg[1] * rz - omg[2] * ry
                uy = vel[1] + omg[2] * rx - omg[0] * rz
            largest_change = max(largest_change, abs(delta))
            # friction: drive the tangential velocity to zero within the Coulomb cone
            old_n = lam[i, 1]
            old_e = lam[i, 2]
            new_n = old_n - ux * geom[i, 5]
            new_e = old_e - uy * geom[i, 5]
            limit = mu * lam[i, 0]
            size = math.sqrt(new_n * new_n + new_e * new_e)
            if size > limit:
                scale = limit / size if size > 0.0 else 0.0
                new_n *= scale
                new_e *= scale
            lam[i, 1] = new_n
            lam[i, 2] = new_e
            dn = new_n - old_n
            de = new_e - old_e
            if dn != 0.0 or de != 0.0:
                _apply_impulse(vel, omg, inv_m, inv_iw, rx, ry, rz, dn, de, 0.0)
            largest_change = max(largest_change, abs(dn), abs(de))
        if largest_change <= PGS_TOLERANCE_N_S:
            break

    loaded = False
    for i in range(n_points):
        if geom[i, 3] < CONTACT_SLOP_M:
            impulse[0] += lam[i, 1]
            impulse[1] += lam[i, 2]
            impulse[2] -= lam[i, 0]
            if lam[i, 0] > 0.0:
                loaded = True

    # The RK4 step moved the body with the unconstrained velocity. Treating the impulse as a
    # constant force over the step, the position and attitude should have moved by
    # dt/2 times the velocity change less: correct them (else a body at rest creeps by
    # a dt^2 / 2 per step under any force the friction holds).
    half_dt = 0.5 * dt
    for a in range(3):
        state[S_POS + a] += half_dt * (vel[a] - vel0[a])
    _rotate_attitude_in_world(state, half_dt * (omg[0] - omg0[0]), half_dt * (omg[1] - omg0[1]),
                              half_dt * (omg[2] - omg0[2]))
    rotation_from_quat(state[S_QUAT], state[S_QUAT + 1], state[S_QUAT + 2], state[S_QUAT + 3], rot)
    # back to the body frame: V = R^T v, omega = R^T omega_ned
    for a in range(3):
        state[S_VEL + a] = rot[0, a] * vel[0] + rot[1, a] * vel[1] + rot[2, a] * vel[2]
        state[S_OMEGA + a] = rot[0, a] * omg[0] + rot[1, a] * omg[1] + rot[2, a] * omg[2]
    # position projection: lift the body out of any remaining penetration
    deepest = 0.0
    for i in range(n_points):
        depth = state[S_POS + 2] + rot[2, 0] * contacts[i, 0] + rot[2, 1] * contacts[i, 1] \
            + rot[2, 2] * contacts[i, 2]
        if depth > deepest:
            deepest = depth
    if deepest > 0.0:
        state[S_POS + 2] -= deepest
    return loaded or deepest > 0.0
