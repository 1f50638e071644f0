"""Control allocation computed from the airframe geometry (no per-frame mixer tables).

Actuator variables: for each rotor its thrust fraction eta = T / T_max in [0, 1]
(T_max = kF w_max^2), then for each tilt servo the change of its angle from the current
linearisation point (rad). The effectiveness matrix B (4 x n_act) maps them to
[roll, pitch, yaw torque (N m, body FRD), collective thrust along body -z (N)]:

    rotor i:  T_max_i * [ r_i x a_i - spin_i (kM_i/kF_i) a_i ;  -a_i.z ]
    servo j:  T_max_k * eta_k * d/dmu of the column of the rotor k it tilts, with
              d a / d mu = tilt_axis x a   (rotation of the rotor axis about the tilt axis)

so the tail servo of a tricopter gets a yaw column from the side force F3 sin(mu) linearised
around the current tilt and tail thrust. Its lateral force is not allocated: the position loop
holds the trim roll against it. Airframes with fixed rotors thrusting in the body x-y plane (the
T-copter's counter-torque pair) get extra rows for the in-plane force with a demand of 0, so
such rotors only make torque (the pair runs at equal speed).

Allocation: u = pinv(B) d, with B's right pseudo-inverse B^T (B B^T)^-1, then desaturation
in priority order roll/pitch > collective thrust > yaw:
  1. roll/pitch + thrust; if a motor leaves [0, 1], shift the collective along the thrust
     direction; if no shift fits, scale roll/pitch down (bisection) until one does;
  2. add the largest fraction of the yaw demand that keeps every motor in [0, 1].
Servo changes are clamped to the servo range (that counts as yaw saturation).

A failed motor (PX4 CA_FAILURE_MODE 1, ControlAllocator.cpp: the motor is removed from the
effectiveness) gets a zero column: the pseudo-inverse spreads the demand over the others and its
command is 0. When the rest cannot control all four axes (a quad without one motor), or can only
hover without yaw torque by running a rotor near zero (a PNPNPN hexacopter: the rotor opposite the
failed one), yaw is given up (its row zeroed, numpy's pseudo-inverse of the rest; where the rotors
can still make a yaw torque, the exact inverse's yaw column fills what is left, step 2 above): roll,
pitch and thrust keep the vehicle level while it turns, the way a multirotor with a failed motor can fly
(Mueller and D'Andrea, "Stability and control of a quadrocopter despite the complete loss of one,
two, or three propellers", ICRA 2014).

Motor command for HIL_ACTUATOR_CONTROLS: the simulator maps u linearly to rotor speed
(w = u w_max) and thrust is kF w^2, so u = sqrt(eta). Servo command: the servo's
[min, max] angle maps linearly onto [-1, 1].
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.airframe import STANDARD_GRAVITY_M_S2, AutopilotAirframe

N_AXES = 4  # roll torque, pitch torque, yaw torque (N m), collective thrust (N)
_BISECTION_STEPS = 12  # roll/pitch scale resolution 2^-12
HOVER_SHARE_MARGIN = 0.5   # with a failed rotor: below this fraction of the mean hover share, yaw is given up


class Allocator:
    """Geometry-based control allocation for one airframe."""

    def __init__(self, airframe: AutopilotAirframe) -> None:
        rotors, servos = airframe.rotors, airframe.servos
        self.n_rotors = len(rotors)
        self.n_servos = len(servos)
        self.n_act = self.n_rotors + self.n_servos
        fixed = [r for r in rotors if r.servo is None]
        self._force_rows = np.array([axis for axis in (0, 1)
                                     if any(abs(r.axis_frd[axis]) > 1e-6 for r in fixed)], dtype=np.int64)
        self.n_rows = N_AXES + len(self._force_rows)
        self._pos = np.array([r.position_frd_m for r in rotors], dtype=np.float64)
        self._axis0 = np.array([r.axis_frd for r in rotors], dtype=np.float64)
        self._drag_arm = np.array([-r.spin * r.km_nm_s2 / r.kf_n_s2 for r in rotors])  # m
        self.thrust_max_per_rotor_n = np.array([r.thrust_max_n for r in rotors])
        self._rotor_servo = np.array([-1 if r.servo is None else r.servo for r in rotors], dtype=np.int64)
        self._tilt_axis = np.array([s.tilt_axis_frd for s in servos], dtype=np.float64).reshape(-1, 3)
        self._tilt_min = np.array([s.min_rad for s in servos], dtype=np.float64)
        self._tilt_max = np.array([s.max_rad for s in servos], dtype=np.float64)
        self._servo_rotor = np.array([_rotor_of_servo(airframe, j) for j in range(self.n_servos)], dtype=np.int64)
        # collective thrust with every rotor at full speed and tilts at 0 rad
        self.thrust_max_n = float(np.sum(self.thrust_max_per_rotor_n * np.maximum(-self._axis0[:, 2], 0.0)))
        if self.thrust_max_n <= airframe.mass_kg * STANDARD_GRAVITY_M_S2:
            raise ValueError(f"airframe {airframe.name}: maximum thrust {self.thrust_max_n:.2f} N cannot "
                             f"lift {airframe.mass_kg} kg")
        self._channel_kind = np.array([0 if c.kind == "motor" else 1 for c in airframe.channels], dtype=np.int64)
        self._channel_index = np.array([c.index for c in airframe.channels], dtype=np.int64)
        self._channel_target = np.array([c.target for c in airframe.channels], dtype=np.int64)
        # state
        self.tilt_rad = np.zeros(self.n_servos)      # linearisation point = last commanded tilt
        self.eta = np.zeros(self.n_rotors)           # last allocated thrust fractions
        self._eta_floor = np.zeros(self.n_rotors)    # linearisation floor for tilted rotors
        self.B = np.zeros((self.n_rows, self.n_act))
        self.M = np.zeros((self.n_act, self.n_rows))
        self.failed_rotors: tuple[int, ...] = ()     # removed from the effectiveness (set_failed_rotors)
        self.yaw_given_up = False
        self._matrices_ready = False
        self.achieved = np.zeros(self.n_rows)        # [torque (3), thrust, in-plane forces] as allocated
        self.force_frd_n = np.zeros(3)               # total rotor force of the last allocation, body FRD
        self.flags = np.zeros(3, dtype=np.bool_)     # roll/pitch reduced, thrust shifted, yaw reduced
        self.motor_u = np.zeros(self.n_rotors)
        self.servo_u = np.zeros(self.n_servos)
        self._eta_lin = np.zeros(self.n_rotors)
        self._trim(airframe.mass_kg * STANDARD_GRAVITY_M_S2)
        self.servo_neutral_u = np.array([s.angle_to_command(0.0) for s in servos])

    # ---------------------------------------------------------------- geometry
    def effectiveness(self) -> np.ndarray:
        """B at the current linearisation point (a copy)."""
        self._update_matrices()
        return self.B.copy()

    def set_failed_rotors(self, rotors) -> None:
        """Remove these rotors (0-based) from the effectiveness from now on (() restores all)."""
        failed = tuple(sorted({int(i) for i in rotors if 0 <= int(i) < self.n_rotors}))
        if failed != self.failed_rotors:
            self.failed_rotors = failed
            self._update_matrices()

    def _update_matrices(self) -> None:
        np.maximum(self.eta, self._eta_floor, out=self._eta_lin)
        _effectiveness_into(self.B, self._pos, self._axis0, self._drag_arm, self.thrust_max_per_rotor_n,
                            self._rotor_servo, self._tilt_axis, self.tilt_rad, self._servo_rotor, self._eta_lin,
                            self._force_rows)
        self.yaw_given_up = False
        if self.failed_rotors:
            self.B[:, list(self.failed_rotors)] = 0.0
        full_rank = _right_pinv_into(self.B, self.M)
        if not full_rank and not self.failed_rotors:
            raise ValueError("effectiveness matrix is rank deficient: the airframe cannot control "
                             "roll, pitch, yaw and thrust independently")
        if self.failed_rotors and (not full_rank or self._hover_leaves_no_margin()):
            yaw_column = self.M[:, 2].copy() if full_rank else np.zeros(self.n_act)
            without_yaw = self.B.copy()
            without_yaw[2, :] = 0.0
            self.M[:, :] = np.linalg.pinv(without_yaw)
            self.M[:, 2] = yaw_column    # yaw fills what roll, pitch and thrust leave (desaturation step 2)
            self.yaw_given_up = True
        self._matrices_ready = True

    def _hover_leaves_no_margin(self) -> bool:
        """Whether the torque-free hover of the rotors left gives a working rotor less than
        HOVER_SHARE_MARGIN of the mean share: it could not slow down to make a torque (a PNPNPN
        hexacopter without one rotor runs the opposite rotor at 0 to cancel the yaw)."""
        working = [i for i in range(self.n_rotors) if i not in self.failed_rotors]
        share = self.M[working, 3]
        return bool(np.min(share) < HOVER_SHARE_MARGIN * np.mean(share))

    def _trim(self, hover_thrust_n: float) -> None:
        """Hover solution (zero torque, weight-sized thrust): the servos' trim tilt and a floor for
        the thrust fractions the servo columns are linearised with."""
        demand = np.array([0.0, 0.0, 0.0, hover_thrust_n])
        self._eta_floor[:] = hover_thrust_n / self.thrust_max_n
        for _ in range(20 if self.n_servos else 1):
            self.allocate(demand)
        self._eta_floor[:] = 0.5 * self.eta * (self._rotor_servo >= 0) + 1e-3
        self.hover_eta = self.eta.copy()
        self.hover_tilt_rad = self.tilt_rad.copy()

    # ---------------------------------------------------------------- allocation
    def allocate(self, demand: np.ndarray) -> None:
        """demand = [roll, pitch, yaw torque (N m), collective thrust (N)] -> self.eta, self.tilt_rad,
        self.motor_u, self.servo_u, self.achieved, self.flags."""
        if self.n_servos or not self._matrices_ready:   # servos move the linearisation point
            self._update_matrices()
        _allocate_kernel(self.B, self.M, demand, self.n_rotors, self.tilt_rad, self._tilt_min, self._tilt_max,
                         self.eta, self.achieved, self.flags, self.motor_u)
        for j in range(self.n_servos):
            self.servo_u[j] = _command_of_angle(self.tilt_rad[j], self._tilt_min[j], self._tilt_max[j])
        _rotor_force(self._axis0, self._rotor_servo, self._tilt_axis, self.tilt_rad, self.thrust_max_per_rotor_n,
                     self.eta, self.force_frd_n)

    def write_controls(self, out_controls: np.ndarray, motor_u: np.ndarray, servo_u: np.ndarray) -> None:
        """Fill HIL_ACTUATOR_CONTROLS.controls[16] through the airframe's channel map (unused = 0)."""
        _write_channels(out_controls, self._channel_kind, self._channel_index, self._channel_target,
                        motor_u, servo_u)

    def reset(self) -> None:
        """Back to the hover trim linearisation point (call on arming)."""
        self.tilt_rad[:] = self.hover_tilt_rad
        self.eta[:] = self.hover_eta


def _rotor_of_servo(airframe: AutopilotAirframe, servo: int) -> int:
    tilted = [i for i, r in enumerate(airframe.rotors) if r.servo == servo]
    if len(tilted) != 1:
        raise ValueError(f"airframe {airframe.name}: servo {servo} must tilt exactly one rotor, tilts {len(tilted)}")
    return tilted[0]


def _command_of_angle(angle_rad: float, min_rad: float, max_rad: float) -> float:
    return 2.0 * (angle_rad - min_rad) / (max_rad - min_rad) - 1.0


# -------------------------------------------------------------------- numba kernels
@njit(cache=True)
def _rotate_about(axis, k, angle, out):
    """Rodrigues: rotate unit vector ``axis`` about unit ``k`` by ``angle`` into out."""
    c = math.cos(angle)
    s = math.sin(angle)
    kd = k[0] * axis[0] + k[1] * axis[1] + k[2] * axis[2]
    cx = k[1] * axis[2] - k[2] * axis[1]
    cy = k[2] * axis[0] - k[0] * axis[2]
    cz = k[0] * axis[1] - k[1] * axis[0]
    out[0] = axis[0] * c + cx * s + k[0] * kd * (1.0 - c)
    out[1] = axis[1] * c + cy * s + k[1] * kd * (1.0 - c)
    out[2] = axis[2] * c + cz * s + k[2] * kd * (1.0 - c)


@njit(cache=True)
def _column(pos, a, drag_arm, scale, force_rows, B, col):
    """B[:, col] = scale * [r x a + drag_arm * a ; -a_z ; a_x and/or a_y (force_rows)]."""
    B[0, col] = scale * (pos[1] * a[2] - pos[2] * a[1] + drag_arm * a[0])
    B[1, col] = scale * (pos[2] * a[0] - pos[0] * a[2] + drag_arm * a[1])
    B[2, col] = scale * (pos[0] * a[1] - pos[1] * a[0] + drag_arm * a[2])
    B[3, col] = -scale * a[2]
    for k in range(force_rows.shape[0]):
        B[4 + k, col] = scale * a[force_rows[k]]


@njit(cache=True)
def _effectiveness_into(B, pos, axis0, drag_arm, tmax, rotor_servo, tilt_axis, tilt, servo_rotor, eta_lin,
                        force_rows):
    n = pos.shape[0]
    a = np.empty(3)
    da = np.empty(3)
    for i in range(n):
        j = rotor_servo[i]
        if j >= 0:
            _rotate_about(axis0[i], tilt_axis[j], tilt[j], a)
        else:
            a[0] = axis0[i, 0]
            a[1] = axis0[i, 1]
            a[2] = axis0[i, 2]
        _column(pos[i], a, drag_arm[i], tmax[i], force_rows, B, i)
    for j in range(servo_rotor.shape[0]):
        i = servo_rotor[j]
        _rotate_about(axis0[i], tilt_axis[j], tilt[j], a)
        k = tilt_axis[j]
        da[0] = k[1] * a[2] - k[2] * a[1]
        da[1] = k[2] * a[0] - k[0] * a[2]
        da[2] = k[0] * a[1] - k[1] * a[0]
        _column(pos[i], da, drag_arm[i], tmax[i] * eta_lin[i], force_rows, B, n + j)


@njit(cache=True)
def _invert(A, out):
    """Gauss-Jordan inverse of a small square matrix with partial pivoting; False if singular."""
    n = A.shape[0]
    m = np.zeros((n, 2 * n))
    scale = 0.0
    for r in range(n):
        for c in range(n):
            m[r, c] = A[r, c]
            scale = max(scale, abs(A[r, c]))
        m[r, n + r] = 1.0
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(m[r, c]) > abs(m[p, c]):
                p = r
        if abs(m[p, c]) <= 1e-12 * scale:
            return False
        if p != c:
            for k in range(2 * n):
                tmp = m[c, k]
                m[c, k] = m[p, k]
                m[p, k] = tmp
        inv = 1.0 / m[c, c]
        for k in range(2 * n):
            m[c, k] *= inv
        for r in range(n):
            if r != c and m[r, c] != 0.0:
                f = m[r, c]
                for k in range(2 * n):
                    m[r, k] -= f * m[c, k]
    for r in range(n):
        for c in range(n):
            out[r, c] = m[r, n + c]
    return True


@njit(cache=True)
def _right_pinv_into(B, M):
    """M = B^T (B B^T)^-1 for a full-row-rank B (rows <= columns); False if rank deficient."""
    rows = B.shape[0]
    n = B.shape[1]
    BBt = np.zeros((rows, rows))
    for r in range(rows):
        for c in range(rows):
            s = 0.0
            for k in range(n):
                s += B[r, k] * B[c, k]
            BBt[r, c] = s
    inv = np.empty((rows, rows))
    if not _invert(BBt, inv):
        return False
    for k in range(n):
        for c in range(rows):
            s = 0.0
            for r in range(rows):
                s += B[r, k] * inv[r, c]
            M[k, c] = s
    return True


@njit(cache=True)
def _shift_range(base, v, n):
    """Interval [lo, hi] of k with 0 <= base + k v <= 1 on the first n entries whose share v of
    the collective is not negative (lo > hi: none). A rotor with a negative share (only with a
    failed rotor: the one opposite it on a quad whose arms differ front to back, which the exact
    zero-torque solution runs slightly below zero) would allow no collective but 0 at all; it is
    left to the final clip at 0 instead, a small torque error."""
    lo = -1e30
    hi = 1e30
    for i in range(n):
        if v[i] > 1e-12:
            lo = max(lo, -base[i] / v[i])
            hi = min(hi, (1.0 - base[i]) / v[i])
        elif v[i] >= -1e-12 and (base[i] < -1e-9 or base[i] > 1.0 + 1e-9):
            return 1.0, -1.0
    return lo, hi


@njit(cache=True)
def _allocate_kernel(B, M, demand, n_rot, tilt, tilt_min, tilt_max, eta, achieved, flags, motor_u):
    n_act = M.shape[0]
    u_rp = np.empty(n_act)
    u_t = np.empty(n_act)
    u_y = np.empty(n_act)
    base = np.empty(n_act)
    for k in range(n_act):
        u_rp[k] = M[k, 0] * demand[0] + M[k, 1] * demand[1]
        u_y[k] = M[k, 2] * demand[2]
        u_t[k] = M[k, 3] * demand[3]
    flags[0] = False
    flags[1] = False
    flags[2] = False
    # thrust direction for the collective shift: the unit-thrust column of the pseudo-inverse
    v = np.empty(n_act)
    for k in range(n_act):
        v[k] = M[k, 3]
    # 1. roll/pitch + thrust, shifting the collective if needed, roll/pitch scaled as last resort
    for k in range(n_act):
        base[k] = u_t[k] + u_rp[k]
    lo, hi = _shift_range(base, v, n_rot)
    if lo > 0.0 or hi < 0.0:
        if lo <= hi:
            shift = lo if lo > 0.0 else hi
        else:
            flags[0] = True
            s_ok = 0.0
            s_bad = 1.0
            for _ in range(_BISECTION_STEPS):
                s = 0.5 * (s_ok + s_bad)
                for k in range(n_act):
                    base[k] = u_t[k] + s * u_rp[k]
                lo2, hi2 = _shift_range(base, v, n_rot)
                if lo2 <= hi2:
                    s_ok = s
                else:
                    s_bad = s
            for k in range(n_act):
                base[k] = u_t[k] + s_ok * u_rp[k]
            lo, hi = _shift_range(base, v, n_rot)
            if lo > hi:  # not even pure thrust fits: keep the thrust direction, clip below
                lo = hi
            shift = lo if lo > 0.0 else (hi if hi < 0.0 else 0.0)
        flags[1] = shift != 0.0
        for k in range(n_act):
            base[k] += shift * v[k]
    # 2. the largest fraction of yaw that keeps the motors inside [0, 1]
    g = 1.0
    for i in range(n_rot):
        if u_y[i] > 1e-12:
            g = min(g, max(0.0, (1.0 - base[i]) / u_y[i]))
        elif u_y[i] < -1e-12:
            g = min(g, max(0.0, -base[i] / u_y[i]))
    flags[2] = g < 1.0
    for i in range(n_rot):
        e = base[i] + g * u_y[i]
        eta[i] = min(1.0, max(0.0, e))
        motor_u[i] = math.sqrt(eta[i])
    act = np.empty(n_act)
    for i in range(n_rot):
        act[i] = eta[i]
    for j in range(n_act - n_rot):
        d = base[n_rot + j] + g * u_y[n_rot + j]
        new_tilt = tilt[j] + d
        if new_tilt > tilt_max[j]:
            new_tilt = tilt_max[j]
            flags[2] = True
        elif new_tilt < tilt_min[j]:
            new_tilt = tilt_min[j]
            flags[2] = True
        act[n_rot + j] = new_tilt - tilt[j]
        tilt[j] = new_tilt
    for r in range(B.shape[0]):
        s = 0.0
        for k in range(n_act):
            s += B[r, k] * act[k]
        achieved[r] = s


@njit(cache=True)
def _rotor_force(axis0, rotor_servo, tilt_axis, tilt, tmax, eta, out):
    """Sum of the rotor thrust vectors (N, body FRD) for thrust fractions eta at the tilts."""
    a = np.empty(3)
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    for i in range(axis0.shape[0]):
        j = rotor_servo[i]
        if j >= 0:
            _rotate_about(axis0[i], tilt_axis[j], tilt[j], a)
        else:
            a[0] = axis0[i, 0]
            a[1] = axis0[i, 1]
            a[2] = axis0[i, 2]
        f = tmax[i] * eta[i]
        out[0] += f * a[0]
        out[1] += f * a[1]
        out[2] += f * a[2]


@njit(cache=True)
def _write_channels(out, kind, index, target, motor_u, servo_u):
    for c in range(out.shape[0]):
        out[c] = 0.0
    for c in range(kind.shape[0]):
        if kind[c] == 0:
            out[index[c]] = motor_u[target[c]]
        else:
            out[index[c]] = servo_u[target[c]]
