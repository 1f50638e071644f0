"""Reading the state out in one kernel call: the buffer behind `Truth` (layout.py T_*)."""

from __future__ import annotations

from numba import njit

from .jit import JIT
from .layout import (N_RIGID, O_MEAN_OMEGA, O_MEAN_SPECIFIC_FORCE, O_ON_GROUND,
                     O_SPECIFIC_FORCE, S_OMEGA, S_POS, S_QUAT, S_VEL, T_MEAN_OMEGA,
                     T_MEAN_SPECIFIC_FORCE, T_OMEGA, T_POS, T_QUAT, T_ROTORS, T_SPECIFIC_FORCE,
                     T_VEL_NED)
from .rigid_body import rotation_from_quat


@njit(**JIT)
def fill_truth(state, out, rot, buf):
    """buf <- the truth layout of state and out (velocity turned into NED); returns on_ground.

    rot is 3x3 scratch; buf holds T_ROTORS + (len(state) - N_RIGID) values.
    """
    rotation_from_quat(state[S_QUAT], state[S_QUAT + 1], state[S_QUAT + 2], state[S_QUAT + 3],
                       rot)
    vx = state[S_VEL]
    vy = state[S_VEL + 1]
    vz = state[S_VEL + 2]
    for a in range(3):
        buf[T_POS + a] = state[S_POS + a]
        buf[T_VEL_NED + a] = rot[a, 0] * vx + rot[a, 1] * vy + rot[a, 2] * vz
        buf[T_OMEGA + a] = state[S_OMEGA + a]
        buf[T_SPECIFIC_FORCE + a] = out[O_SPECIFIC_FORCE + a]
        buf[T_MEAN_SPECIFIC_FORCE + a] = out[O_MEAN_SPECIFIC_FORCE + a]
        buf[T_MEAN_OMEGA + a] = out[O_MEAN_OMEGA + a]
    for a in range(4):
        buf[T_QUAT + a] = state[S_QUAT + a]
    for k in range(state.shape[0] - N_RIGID):
        buf[T_ROTORS + k] = state[N_RIGID + k]
    return out[O_ON_GROUND] != 0.0
