"""In-plane rotor drag (the rotor "H-force"), as a wrench linear in the body's motion.

A spinning rotor moving edgewise through the air feels a force against the air-relative
velocity of its hub in the rotor plane, proportional to its speed (the blade-flapping and
profile-drag term of Martin & Salaun, ICRA 2010, as PX4's Gazebo motor model applies it):

    F_i = -c_i |w_i| P_i v_hub,   P_i = I - a_i a_i^T,   v_hub = va + omega x r_i

(c_i: the rotor's `inplane_drag_n_s2_m`, a_i: its axis at the stage time, r_i: its hub,
va: the air-relative velocity of the centre of mass, all FRD). It acts at the hub, so it also
has the moment r_i x F_i. A stopped rotor feels none: a disarmed vehicle in wind only has the
airframe's own body drag. Summed over the rotors, with S_i x = r_i x x,

    F = -(A va + B omega),    A = sum k_i P_i,   B = -sum k_i P_i S_i,   k_i = c_i |w_i|
    M = -(B^T va + D omega),  D = -sum k_i S_i P_i S_i
(B^T = sum k_i S_i P_i, as P_i is symmetric and S_i antisymmetric.)

The rotor stage kernel fills A, B, D once per RK4 stage time (from each fixed rotor's matrices at
k = 1, `unit_drag_matrices`, scaled by k; tilting rotors are rebuilt at their stage angle); the
derivative applies them to the state's velocity and rate at each evaluation, unless no rotor
spins (W_DRAG_ACTIVE = 0).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .jit import JIT
from .layout import (N_DRAG_MATRIX, N_WRENCH, W_DRAG_ACTIVE, W_DRAG_F_RATE, W_DRAG_F_VEL,
                     W_DRAG_M_RATE)


@njit(inline="always", **JIT)
def _add_column(row, base, n, scale, x, y, z):
    """row[base + 3 m + n] += scale * (x, y, z)[m]: column n of a row-major 3x3 matrix."""
    row[base + n] += scale * x
    row[base + 3 + n] += scale * y
    row[base + 6 + n] += scale * z


@njit(**JIT)
def accumulate_inplane_drag(row, k, ax, ay, az, rx, ry, rz):
    """Add one rotor (k = c |w| in N/(m/s), unit axis a, hub r, FRD) to A, B, D of a stage row."""
    for n in range(3):
        ex = 1.0 if n == 0 else 0.0
        ey = 1.0 if n == 1 else 0.0
        ez = 1.0 if n == 2 else 0.0
        # P e_n: column n of A
        dot = ax * ex + ay * ey + az * ez
        _add_column(row, W_DRAG_F_VEL, n, k, ex - ax * dot, ey - ay * dot, ez - az * dot)
        # u = r x e_n = S e_n, P u and r x (P u): columns of -B and -D
        ux = ry * ez - rz * ey
        uy = rz * ex - rx * ez
        uz = rx * ey - ry * ex
        dot = ax * ux + ay * uy + az * uz
        qx = ux - ax * dot
        qy = uy - ay * dot
        qz = uz - az * dot
        _add_column(row, W_DRAG_F_RATE, n, -k, qx, qy, qz)
        _add_column(row, W_DRAG_M_RATE, n, -k, ry * qz - rz * qy, rz * qx - rx * qz,
                    rx * qy - ry * qx)


def unit_drag_matrices(axis_frd, position_frd_m) -> np.ndarray:
    """(N_DRAG_MATRIX,) A, B, D of one rotor at c |w| = 1 (axis: unit FRD, hub: FRD m)."""
    row = np.zeros(N_WRENCH)
    accumulate_inplane_drag(row, 1.0, float(axis_frd[0]), float(axis_frd[1]), float(axis_frd[2]),
                            float(position_frd_m[0]), float(position_frd_m[1]),
                            float(position_frd_m[2]))
    return row[W_DRAG_F_VEL:W_DRAG_F_VEL + N_DRAG_MATRIX].copy()


@njit(inline="always", **JIT)
def _force(row, m, vax, vay, vaz, wx, wy, wz):
    """-(A va + B omega)[m]."""
    a = W_DRAG_F_VEL + 3 * m
    b = W_DRAG_F_RATE + 3 * m
    return -(row[a] * vax + row[a + 1] * vay + row[a + 2] * vaz
             + row[b] * wx + row[b + 1] * wy + row[b + 2] * wz)


@njit(inline="always", **JIT)
def _moment(row, m, vax, vay, vaz, wx, wy, wz):
    """-(B^T va + D omega)[m]."""
    b = W_DRAG_F_RATE + m  # column m of B
    d = W_DRAG_M_RATE + 3 * m
    return -(row[b] * vax + row[b + 3] * vay + row[b + 6] * vaz
             + row[d] * wx + row[d + 1] * wy + row[d + 2] * wz)


@njit(inline="always", **JIT)  # inlined: a called 6-tuple return doubles the RK4's cost
def inplane_drag_wrench(row, vax, vay, vaz, wx, wy, wz):
    """(Fx, Fy, Fz, Mx, My, Mz), FRD N and N m, of the summed in-plane rotor drag of a stage row
    at air-relative velocity va (FRD, m/s) and body rate omega (FRD, rad/s)."""
    if row[W_DRAG_ACTIVE] == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return (_force(row, 0, vax, vay, vaz, wx, wy, wz),
            _force(row, 1, vax, vay, vaz, wx, wy, wz),
            _force(row, 2, vax, vay, vaz, wx, wy, wz),
            _moment(row, 0, vax, vay, vaz, wx, wy, wz),
            _moment(row, 1, vax, vay, vaz, wx, wy, wz),
            _moment(row, 2, vax, vay, vaz, wx, wy, wz))
