"""The control cascade run once per sensor sample:

    setpoint -> velocity_setpoint -> velocity_control (thrust vector) -> attitude_from_thrust
             -> attitude_control (rate setpoint) -> filter_rates -> rate_control (angular
             acceleration) -> torque_from_alpha -> Allocator -> HIL_ACTUATOR_CONTROLS

All stages are numba kernels called from one compiled step; this module holds their state
(integrators, filters, yaw hold), converts parameters into gain vectors and handles the
disarmed and idle cases.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from numba import njit

from autopilot.airframe import AutopilotAirframe
from autopilot.control.allocation import Allocator
from autopilot.control import attitude_control as att
from autopilot.control import position_control as pos
from autopilot.control import rate_control as rc
from autopilot.control.outputs import ControlOutputs
from autopilot.estimator.attitude_filter import quat_to_dcm
from autopilot.setpoint import Setpoint

CONTROL_RATE_HZ = 250.0      # HIL_SENSOR rate the filter coefficients are designed for
NOMINAL_DT_S = 1.0 / CONTROL_RATE_HZ
MAX_DT_S = 0.02              # a longer gap between control calls is integrated as 20 ms
MIN_DT_S = 1e-4

# output vector layout
O_VEL_SP, O_ACC_SP, O_THR_SP, O_Q_SP, O_RATE_SP, O_ALPHA, O_TORQUE = 0, 3, 6, 9, 13, 16, 19
O_THRUST_N, O_COLLECTIVE, O_AT_MIN, O_YAW_SP = 22, 23, 24, 25
O_SIZE = 26


@njit(cache=True)
def cascade_step(q, omega, xc, accel_ned, acc_f, yaw_now, sp, pg, ag, rg, fc, fstate, vel_int, rate_int, yaw_hold,
                 unallocated, rotor_force_frd, mass_kg, J, thrust_max_n, dt, out, demand):
    """One pass of the cascade; writes out[] and demand = [torque (3) N m, thrust N].
    rotor_force_frd: the rotors' force of the previous allocation; its in-plane part (body x, y)
    is cancelled by an acceleration feed-forward."""
    vel_sp = out[O_VEL_SP:O_VEL_SP + 3]
    acc_sp = out[O_ACC_SP:O_ACC_SP + 3]
    thr_sp = out[O_THR_SP:O_THR_SP + 3]
    q_sp = out[O_Q_SP:O_Q_SP + 4]
    rate_sp = out[O_RATE_SP:O_RATE_SP + 3]
    alpha = out[O_ALPHA:O_ALPHA + 3]
    torque = out[O_TORQUE:O_TORQUE + 3]
    pos.velocity_setpoint(xc[0:3], sp, pg, vel_sp)
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    acc_ff = np.empty(3)
    for i in range(3):
        acc_ff[i] = -(R[i, 0] * rotor_force_frd[0] + R[i, 1] * rotor_force_frd[1]) / mass_kg
    pos.filter_acceleration(accel_ned, pg, acc_f)
    at_min = pos.velocity_control(xc[3:6], acc_f, vel_sp, acc_ff, pg, vel_int, dt, acc_sp, thr_sp)
    yaw = sp[pos.SP_YAW]
    if math.isnan(yaw):
        if math.isnan(yaw_hold[0]):
            yaw_hold[0] = yaw_now
        yaw = yaw_hold[0]
    else:
        yaw_hold[0] = math.nan
    out[O_YAW_SP] = yaw
    att.attitude_from_thrust(thr_sp, yaw, q_sp)
    att.attitude_control(q, q_sp, ag, rate_sp)
    omega_f = np.empty(3)
    deriv = np.empty(3)
    rc.filter_rates(omega, fc, fstate, dt, omega_f, deriv)
    rc.rate_control(rate_sp, omega_f, deriv, rg, rate_int, unallocated, dt, True, alpha)
    rc.torque_from_alpha(alpha, omega_f, J, torque)
    collective = math.sqrt(thr_sp[0] ** 2 + thr_sp[1] ** 2 + thr_sp[2] ** 2)
    out[O_COLLECTIVE] = collective
    out[O_THRUST_N] = collective * thrust_max_n
    out[O_AT_MIN] = 1.0 if at_min else 0.0
    for i in range(3):
        demand[i] = torque[i]
    demand[3] = out[O_THRUST_N]


class ControlCascade:
    """State and parameters of the cascade for one airframe."""

    def __init__(self, airframe: AutopilotAirframe, allocator: Allocator, params: Mapping[str, float]) -> None:
        self._allocator = allocator
        self._J = np.array(airframe.inertia_frd_kg_m2, dtype=np.float64)
        self._mass_kg = airframe.mass_kg
        self._pg = np.zeros(pos.G_SIZE)
        self._ag = np.zeros(att.A_SIZE)
        self._rg = np.zeros(rc.R_SIZE)
        self._fc = np.zeros(rc.C_SIZE)
        self._fstate = np.zeros(rc.F_SIZE)
        self._vel_int = np.zeros(3)
        self._rate_int = np.zeros(3)
        self._yaw_hold = np.full(1, math.nan)
        self._sp = np.zeros(pos.SP_SIZE)
        self._out = np.zeros(O_SIZE)
        self._demand = np.zeros(4)
        self._unallocated = np.zeros(3)
        self._acc_f = np.zeros(3)          # low-passed estimated acceleration, NED m/s^2 (velocity D term)
        self._motor_u = np.zeros(allocator.n_rotors)
        self._servo_u = allocator.servo_neutral_u.copy()
        self._mode = "disarmed"
        self._t_us = 0
        self._t_last: int | None = None
        self.apply_params(params)

    def apply_params(self, p: Mapping[str, float]) -> None:
        g = self._pg
        g[pos.G_XY_P], g[pos.G_Z_P] = p["MPC_XY_P"], p["MPC_Z_P"]
        g[pos.G_XY_VEL_P], g[pos.G_XY_VEL_I], g[pos.G_XY_VEL_D] = (
            p["MPC_XY_VEL_P_ACC"], p["MPC_XY_VEL_I_ACC"], p["MPC_XY_VEL_D_ACC"])
        g[pos.G_Z_VEL_P], g[pos.G_Z_VEL_I], g[pos.G_Z_VEL_D] = (
            p["MPC_Z_VEL_P_ACC"], p["MPC_Z_VEL_I_ACC"], p["MPC_Z_VEL_D_ACC"])
        g[pos.G_VEL_MAX_XY], g[pos.G_VEL_MAX_UP], g[pos.G_VEL_MAX_DN] = (
            p["MPC_XY_VEL_MAX"], p["MPC_Z_VEL_MAX_UP"], p["MPC_Z_VEL_MAX_DN"])
        g[pos.G_TILT_MAX_RAD] = math.radians(p["MPC_TILTMAX_AIR"])
        g[pos.G_THR_MIN], g[pos.G_THR_MAX], g[pos.G_THR_HOVER] = (
            p["MPC_THR_MIN"], p["MPC_THR_MAX"], p["MPC_THR_HOVER"])
        g[pos.G_ACC_D_ALPHA] = rc.first_order_alpha(p["MPC_VELD_LP"], CONTROL_RATE_HZ)
        a = self._ag
        a[att.A_ROLL_P], a[att.A_PITCH_P], a[att.A_YAW_P] = p["MC_ROLL_P"], p["MC_PITCH_P"], p["MC_YAW_P"]
        a[att.A_YAW_WEIGHT] = p["MC_YAW_WEIGHT"]
        a[att.A_RATE_MAX:att.A_RATE_MAX + 3] = np.radians(
            [p["MC_ROLLRATE_MAX"], p["MC_PITCHRATE_MAX"], p["MC_YAWRATE_MAX"]])
        for axis, (name, short) in enumerate((("ROLL", "RR"), ("PITCH", "PR"), ("YAW", "YR"))):
            o = rc.R_STRIDE * axis
            self._rg[o + rc.R_P] = p[f"MC_{name}RATE_P"]
            self._rg[o + rc.R_I] = p[f"MC_{name}RATE_I"]
            self._rg[o + rc.R_D] = p[f"MC_{name}RATE_D"]
            self._rg[o + rc.R_FF] = p[f"MC_{name}RATE_FF"]
            self._rg[o + rc.R_INT_LIM] = p[f"MC_{short}_INT_LIM"]
        rc.butterworth2_coefficients(p["IMU_GYRO_CUTOFF"], CONTROL_RATE_HZ, self._fc)
        self._fc[rc.C_D_ALPHA] = rc.first_order_alpha(p["IMU_DGYRO_CUTOFF"], CONTROL_RATE_HZ)
        self._idle_u = p["MOT_IDLE_U"]

    def reset(self) -> None:
        self._vel_int[:] = 0.0
        self._rate_int[:] = 0.0
        self._fstate[:] = 0.0
        self._yaw_hold[0] = math.nan
        self._unallocated[:] = 0.0
        self._acc_f[:] = 0.0
        self._t_last = None
        self._allocator.reset()

    def run(self, t_us: int, estimator, setpoint: Setpoint, armed: bool, out_controls: np.ndarray) -> None:
        self._t_us = t_us
        alloc = self._allocator
        if not armed or setpoint.idle:
            if self._mode == "flying" or self._t_last is not None:
                self.reset()
            self._mode = "idle" if armed else "disarmed"
            self._motor_u[:] = self._idle_u if armed else 0.0
            # what the motors give now: thrust fraction u^2 at idle (motor u maps to rotor speed)
            self._out[O_COLLECTIVE] = self._idle_u * self._idle_u if armed else 0.0
            self._out[O_THRUST_N] = self._out[O_COLLECTIVE] * alloc.thrust_max_n
            self._out[O_AT_MIN] = 1.0
            self._servo_u[:] = alloc.servo_neutral_u
            alloc.write_controls(out_controls, self._motor_u, self._servo_u)
            return
        if self._t_last is None:
            dt = NOMINAL_DT_S
        else:
            dt = min(MAX_DT_S, max(MIN_DT_S, (t_us - self._t_last) * 1e-6))
        self._t_last = t_us
        self._mode = "flying"
        sp = self._sp
        sp[0:3] = setpoint.pos_ned_m
        sp[3:6] = setpoint.vel_ned_m_s
        sp[pos.SP_YAW] = setpoint.yaw_rad
        sp[pos.SP_MAX_UP] = setpoint.max_climb_m_s
        sp[pos.SP_MAX_DN] = setpoint.max_descent_m_s
        sp[pos.SP_MAX_XY] = setpoint.max_speed_xy_m_s
        cascade_step(estimator.q, estimator.omega_frd, estimator.xc, estimator.accel_ned, self._acc_f,
                     estimator.yaw_rad, sp,
                     self._pg, self._ag, self._rg, self._fc, self._fstate, self._vel_int, self._rate_int,
                     self._yaw_hold, self._unallocated, alloc.force_frd_n, self._mass_kg, self._J,
                     alloc.thrust_max_n, dt, self._out, self._demand)
        alloc.allocate(self._demand)
        for i in range(3):
            self._unallocated[i] = self._demand[i] - alloc.achieved[i]
        self._motor_u[:] = alloc.motor_u
        self._servo_u[:] = alloc.servo_u
        alloc.write_controls(out_controls, self._motor_u, self._servo_u)

    @property
    def collective_thrust(self) -> float:
        return float(self._out[O_COLLECTIVE])

    def snapshot(self) -> ControlOutputs:
        o = self._out
        q = o[O_Q_SP:O_Q_SP + 4].copy()
        roll = math.atan2(2.0 * (q[0] * q[1] + q[2] * q[3]), 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (q[0] * q[2] - q[3] * q[1]))))
        flags = self._allocator.flags
        flying = self._mode == "flying"
        return ControlOutputs(
            t_us=self._t_us, mode=self._mode, vel_sp_ned_m_s=o[O_VEL_SP:O_VEL_SP + 3].copy(),
            accel_sp_ned_m_s2=o[O_ACC_SP:O_ACC_SP + 3].copy(), thrust_sp_ned=o[O_THR_SP:O_THR_SP + 3].copy(),
            q_sp_ned_frd=q, roll_sp_rad=roll, pitch_sp_rad=pitch, yaw_sp_rad=float(o[O_YAW_SP]),
            rate_sp_frd_rad_s=o[O_RATE_SP:O_RATE_SP + 3].copy(), torque_sp_frd_nm=o[O_TORQUE:O_TORQUE + 3].copy(),
            thrust_sp_n=float(o[O_THRUST_N]), collective_thrust=float(o[O_COLLECTIVE]),
            torque_achieved_frd_nm=self._allocator.achieved[0:3].copy(),
            thrust_achieved_n=float(self._allocator.achieved[3]),
            motor_u=self._motor_u.copy(), servo_u=self._servo_u.copy(),
            saturated_roll_pitch=flying and bool(flags[0]), saturated_yaw=flying and bool(flags[2]),
            saturated_thrust=flying and bool(flags[1]), thrust_at_min=flying and bool(o[O_AT_MIN] > 0.5))
