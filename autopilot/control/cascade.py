"""The control cascade run once per sensor sample:

    setpoint -> velocity_setpoint -> velocity_control (thrust vector) -> attitude_from_thrust
             -> attitude_control (rate setpoint) -> filter_rates -> rate_control (angular
             acceleration) -> torque_from_alpha -> Allocator -> HIL_ACTUATOR_CONTROLS

A setpoint with an attitude (offboard SET_ATTITUDE_TARGET) enters at attitude_control with its
collective thrust along the attitude's body -z axis; one with body rates enters at rate_control
(thrust along the current body -z axis), not limited by MC_*RATE_MAX, which bounds the attitude
controller's output only (PX4 mc_att_control; attitude_control.py). The outer loops do not run then (their integrators are
kept as they were; the yaw hold is released).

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
from autopilot.estimator.layout import (NAV_ACCEL_NED_M_S2, NAV_OMEGA_FRD_RAD_S, NAV_POS_NED_M, NAV_Q_NED_FRD,
                                        NAV_VEL_NED_M_S)
from autopilot.setpoint import Setpoint
from contract.hil_timing import SENSOR_RATE_HZ

CONTROL_RATE_HZ = float(SENSOR_RATE_HZ)   # HIL_SENSOR rate the filter coefficients are designed for
NOMINAL_DT_S = 1.0 / CONTROL_RATE_HZ
MAX_DT_S = 0.02              # a longer gap between control calls is integrated as 20 ms
MIN_DT_S = 1e-4

# ---- inputs of one pass (ControlCascade._inputs): the setpoint in position_control's SP_* slots, then
IN_SETPOINT = 0
IN_DT_S = pos.SP_SIZE                  # time since the previous pass
IN_ROTOR_FORCE_FRD_N = IN_DT_S + 1     # 3: the rotors' force of the previous allocation, body FRD
IN_Q_SP = IN_ROTOR_FORCE_FRD_N + 3     # 4: attitude setpoint q_ned_frd [w, x, y, z]; NaN: none
IN_RATE_SP = IN_Q_SP + 4               # 3: body-rate setpoint, body FRD rad/s; NaN: none
IN_THRUST = IN_RATE_SP + 3             # collective thrust 0..1 with an attitude or rate setpoint
N_INPUTS = IN_THRUST + 1

# ---- parameters (ControlCascade._params): each stage's gain vector in its module's layout, then the airframe
P_POS_GAINS = 0                                # position_control G_* slots
P_ATT_GAINS = P_POS_GAINS + pos.G_SIZE         # attitude_control A_* slots
P_RATE_GAINS = P_ATT_GAINS + att.A_SIZE        # rate_control R_* slots
P_GYRO_FILTER = P_RATE_GAINS + rc.R_SIZE       # rate_control C_* slots (filter coefficients)
P_MASS_KG = P_GYRO_FILTER + rc.C_SIZE
P_THRUST_MAX_N = P_MASS_KG + 1                 # collective thrust of all rotors at full speed
N_PARAMS = P_THRUST_MAX_N + 1

# ---- memory between passes (ControlCascade._memory): integrators, filters, yaw hold
M_ACCEL_LPF_NED_M_S2 = 0                       # 3: low-passed estimated acceleration (velocity D term)
M_RATE_FILTER = 3                              # rate_control F_* slots (gyro filters' state)
M_VEL_INT_NED_M_S2 = M_RATE_FILTER + rc.F_SIZE  # 3: velocity integrator, acceleration units
M_RATE_INT_FRD_RAD_S2 = M_VEL_INT_NED_M_S2 + 3  # 3: body-rate integrator, angular acceleration units
M_YAW_HOLD_RAD = M_RATE_INT_FRD_RAD_S2 + 3     # yaw held while the setpoint has none (NaN: not held)
M_UNALLOCATED_FRD_NM = M_YAW_HOLD_RAD + 1      # 3: torque demanded but not allocated last pass
N_MEMORY = M_UNALLOCATED_FRD_NM + 3

# ---- output vector layout (ControlCascade._out)
O_VEL_SP, O_ACC_SP, O_THR_SP, O_Q_SP, O_RATE_SP, O_ALPHA, O_TORQUE = 0, 3, 6, 9, 13, 16, 19
O_THRUST_N, O_COLLECTIVE, O_AT_MIN, O_YAW_SP = 22, 23, 24, 25
O_SIZE = 26
N_DEMAND = 4                                   # demand: torque (3) N m, body FRD, then thrust N


@njit(cache=True)
def cascade_step(nav, inputs, params, inertia, memory, out, demand):
    """One pass of the cascade on the estimate nav (estimator/layout.py NAV_*), with the inputs,
    parameters and memory laid out as above and the inertia (3x3, body FRD, kg m^2); writes
    out[] and demand = [torque (3) N m, thrust N]. The rate setpoint comes from the attitude
    setpoint (IN_Q_SP), the body-rate setpoint (IN_RATE_SP) or the outer loops, in that order of
    precedence (_outer_loops); the setpoint's yaw-rate feed-forward (SP_YAWSPEED, NaN: none) is
    added to what attitude control asks for."""
    q = nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4]
    omega = nav[NAV_OMEGA_FRD_RAD_S:NAV_OMEGA_FRD_RAD_S + 3]
    sp = inputs[IN_SETPOINT:IN_SETPOINT + pos.SP_SIZE]
    dt = inputs[IN_DT_S]
    q_in = inputs[IN_Q_SP:IN_Q_SP + 4]
    rates_in = inputs[IN_RATE_SP:IN_RATE_SP + 3]
    ag = params[P_ATT_GAINS:P_ATT_GAINS + att.A_SIZE]
    rg = params[P_RATE_GAINS:P_RATE_GAINS + rc.R_SIZE]
    fc = params[P_GYRO_FILTER:P_GYRO_FILTER + rc.C_SIZE]
    pg = params[P_POS_GAINS:P_POS_GAINS + pos.G_SIZE]
    fstate = memory[M_RATE_FILTER:M_RATE_FILTER + rc.F_SIZE]
    rate_int = memory[M_RATE_INT_FRD_RAD_S2:M_RATE_INT_FRD_RAD_S2 + 3]
    unallocated = memory[M_UNALLOCATED_FRD_NM:M_UNALLOCATED_FRD_NM + 3]
    thr_sp = out[O_THR_SP:O_THR_SP + 3]
    q_sp = out[O_Q_SP:O_Q_SP + 4]
    rate_sp = out[O_RATE_SP:O_RATE_SP + 3]
    alpha = out[O_ALPHA:O_ALPHA + 3]
    torque = out[O_TORQUE:O_TORQUE + 3]
    pos.filter_acceleration(nav[NAV_ACCEL_NED_M_S2:NAV_ACCEL_NED_M_S2 + 3], pg,
                            memory[M_ACCEL_LPF_NED_M_S2:M_ACCEL_LPF_NED_M_S2 + 3])
    if not math.isnan(q_in[0]) or not math.isnan(rates_in[0]):
        collective = min(1.0, max(0.0, inputs[IN_THRUST]))
        _inner_loop_setpoint(q, q_in, rates_in, collective, ag, memory, out)
        at_min = collective <= pg[pos.G_THR_MIN]
    else:
        at_min = _outer_loops(nav, inputs, params, memory, out)
    if math.isnan(q_in[0]) and not math.isnan(rates_in[0]):
        att.pass_rates(rates_in, rate_sp)
    else:
        att.attitude_control(q, q_sp, ag, rate_sp)
        att.add_yawspeed_feedforward(q, sp[pos.SP_YAWSPEED], ag, rate_sp)
    omega_f = np.empty(3)
    deriv = np.empty(3)
    rc.filter_rates(omega, fc, fstate, dt, omega_f, deriv)
    rc.rate_control(rate_sp, omega_f, deriv, rg, rate_int, unallocated, dt, True, alpha)
    rc.torque_from_alpha(alpha, omega_f, inertia, torque)
    collective = math.sqrt(thr_sp[0] ** 2 + thr_sp[1] ** 2 + thr_sp[2] ** 2)
    out[O_COLLECTIVE] = collective
    out[O_THRUST_N] = collective * params[P_THRUST_MAX_N]
    out[O_AT_MIN] = 1.0 if at_min else 0.0
    for i in range(3):
        demand[i] = torque[i]
    demand[3] = out[O_THRUST_N]


@njit(cache=True)
def _outer_loops(nav, inputs, params, memory, out):
    """Position -> velocity -> thrust vector -> attitude setpoint (out O_VEL_SP, O_ACC_SP,
    O_THR_SP, O_Q_SP, O_YAW_SP). The in-plane part (body x, y) of the rotor force of the previous
    allocation is cancelled by an acceleration feed-forward, to which the setpoint's own
    (SP_ACC, NaN: none) is added. Yaw NaN: the yaw held since it became NaN, or, with a yaw-rate
    feed-forward, the current yaw (the rate alone turns the vehicle: PX4 PositionControl takes
    the current yaw for a NaN one). Returns True when the collective sits at MPC_THR_MIN."""
    q = nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4]
    sp = inputs[IN_SETPOINT:IN_SETPOINT + pos.SP_SIZE]
    rotor_force_frd = inputs[IN_ROTOR_FORCE_FRD_N:IN_ROTOR_FORCE_FRD_N + 3]
    pg = params[P_POS_GAINS:P_POS_GAINS + pos.G_SIZE]
    mass_kg = params[P_MASS_KG]
    vel_sp = out[O_VEL_SP:O_VEL_SP + 3]
    thr_sp = out[O_THR_SP:O_THR_SP + 3]
    pos.velocity_setpoint(nav[NAV_POS_NED_M:NAV_POS_NED_M + 3], sp, pg, vel_sp)
    R = np.empty((3, 3))
    quat_to_dcm(q, R)
    acc_ff = np.empty(3)
    for i in range(3):
        acc_ff[i] = -(R[i, 0] * rotor_force_frd[0] + R[i, 1] * rotor_force_frd[1]) / mass_kg
        acc_sp_ff = sp[pos.SP_ACC + i]
        if not math.isnan(acc_sp_ff):
            acc_ff[i] += acc_sp_ff
    at_min = pos.velocity_control(nav[NAV_VEL_NED_M_S:NAV_VEL_NED_M_S + 3],
                                  memory[M_ACCEL_LPF_NED_M_S2:M_ACCEL_LPF_NED_M_S2 + 3], vel_sp, acc_ff, pg,
                                  memory[M_VEL_INT_NED_M_S2:M_VEL_INT_NED_M_S2 + 3], inputs[IN_DT_S],
                                  out[O_ACC_SP:O_ACC_SP + 3], thr_sp)
    yaw = sp[pos.SP_YAW]
    if math.isnan(yaw) and not math.isnan(sp[pos.SP_YAWSPEED]):
        yaw = _yaw_rad(q)
        memory[M_YAW_HOLD_RAD] = math.nan
    elif math.isnan(yaw):
        if math.isnan(memory[M_YAW_HOLD_RAD]):
            memory[M_YAW_HOLD_RAD] = _yaw_rad(q)
        yaw = memory[M_YAW_HOLD_RAD]
    else:
        memory[M_YAW_HOLD_RAD] = math.nan
    out[O_YAW_SP] = yaw
    att.attitude_from_thrust(thr_sp, yaw, out[O_Q_SP:O_Q_SP + 4])
    return at_min


@njit(cache=True)
def _inner_loop_setpoint(q, q_in, rates_in, collective, ag, memory, out):
    """An attitude setpoint q_in, or (q_in NaN) body rates flown from the current attitude q: the
    attitude setpoint, thrust vector (collective along its body -z axis) and yaw setpoint outputs;
    the velocity and acceleration outputs are NaN (the outer loops do not run) and the yaw hold
    is released."""
    q_sp = out[O_Q_SP:O_Q_SP + 4]
    for i in range(4):
        q_sp[i] = q[i] if math.isnan(q_in[0]) else q_in[i]
    att.thrust_along_body_z(q_sp, collective, out[O_THR_SP:O_THR_SP + 3])
    out[O_YAW_SP] = _yaw_rad(q_sp)
    memory[M_YAW_HOLD_RAD] = math.nan
    for i in range(3):
        out[O_VEL_SP + i] = math.nan
        out[O_ACC_SP + i] = math.nan


@njit(cache=True)
def _yaw_rad(q):
    """Yaw (ZYX Euler) of q = [w, x, y, z], body FRD -> NED."""
    return math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))


class ControlCascade:
    """State and parameters of the cascade for one airframe."""

    def __init__(self, airframe: AutopilotAirframe, allocator: Allocator, params: Mapping[str, float]) -> None:
        self._allocator = allocator
        self._inertia = np.array(airframe.inertia_frd_kg_m2, dtype=np.float64)
        self._params = np.zeros(N_PARAMS)
        self._params[P_MASS_KG] = airframe.mass_kg
        self._params[P_THRUST_MAX_N] = allocator.thrust_max_n
        self._memory = np.zeros(N_MEMORY)
        self._memory[M_YAW_HOLD_RAD] = math.nan
        self._inputs = np.zeros(N_INPUTS)
        self._sp = self._inputs[IN_SETPOINT:IN_SETPOINT + pos.SP_SIZE]
        self._unallocated = self._memory[M_UNALLOCATED_FRD_NM:M_UNALLOCATED_FRD_NM + 3]
        self._out = np.zeros(O_SIZE)
        self._demand = np.zeros(N_DEMAND)
        self._motor_u = np.zeros(allocator.n_rotors)
        self._servo_u = allocator.servo_neutral_u.copy()
        self._mode = "disarmed"
        self._t_us = 0
        self._t_last_us: int | None = None
        self.apply_params(params)

    def apply_params(self, p: Mapping[str, float]) -> None:
        g = self._params[P_POS_GAINS:P_POS_GAINS + pos.G_SIZE]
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
        a = self._params[P_ATT_GAINS:P_ATT_GAINS + att.A_SIZE]
        a[att.A_ROLL_P], a[att.A_PITCH_P], a[att.A_YAW_P] = p["MC_ROLL_P"], p["MC_PITCH_P"], p["MC_YAW_P"]
        a[att.A_YAW_WEIGHT] = p["MC_YAW_WEIGHT"]
        a[att.A_RATE_MAX:att.A_RATE_MAX + 3] = np.radians(
            [p["MC_ROLLRATE_MAX"], p["MC_PITCHRATE_MAX"], p["MC_YAWRATE_MAX"]])
        r = self._params[P_RATE_GAINS:P_RATE_GAINS + rc.R_SIZE]
        for axis, (name, short) in enumerate((("ROLL", "RR"), ("PITCH", "PR"), ("YAW", "YR"))):
            o = rc.R_STRIDE * axis
            r[o + rc.R_P] = p[f"MC_{name}RATE_P"]
            r[o + rc.R_I] = p[f"MC_{name}RATE_I"]
            r[o + rc.R_D] = p[f"MC_{name}RATE_D"]
            r[o + rc.R_FF] = p[f"MC_{name}RATE_FF"]
            r[o + rc.R_INT_LIM] = p[f"MC_{short}_INT_LIM"]
        fc = self._params[P_GYRO_FILTER:P_GYRO_FILTER + rc.C_SIZE]
        rc.butterworth2_coefficients(p["IMU_GYRO_CUTOFF"], CONTROL_RATE_HZ, fc)
        fc[rc.C_D_ALPHA] = rc.first_order_alpha(p["IMU_DGYRO_CUTOFF"], CONTROL_RATE_HZ)
        self._idle_u = p["MOT_IDLE_U"]

    def reset(self) -> None:
        self._memory[:] = 0.0
        self._memory[M_YAW_HOLD_RAD] = math.nan
        self._t_last_us = None
        self._allocator.reset()

    def run(self, t_us: int, state, setpoint: Setpoint, armed: bool, out_controls: np.ndarray) -> None:
        """One pass on the estimate view `state` (estimator/view.py EstimateView)."""
        self._t_us = t_us
        alloc = self._allocator
        if not armed or setpoint.idle:
            if self._mode == "flying" or self._t_last_us is not None:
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
        if self._t_last_us is None:
            dt = NOMINAL_DT_S
        else:
            dt = min(MAX_DT_S, max(MIN_DT_S, (t_us - self._t_last_us) * 1e-6))
        self._t_last_us = t_us
        self._mode = "flying"
        sp = self._sp
        sp[pos.SP_POS:pos.SP_POS + 3] = setpoint.pos_ned_m
        sp[pos.SP_VEL:pos.SP_VEL + 3] = setpoint.vel_ned_m_s
        sp[pos.SP_YAW] = setpoint.yaw_rad
        sp[pos.SP_MAX_UP] = setpoint.max_climb_m_s
        sp[pos.SP_MAX_DN] = setpoint.max_descent_m_s
        sp[pos.SP_MAX_XY] = setpoint.max_speed_xy_m_s
        sp[pos.SP_ACC:pos.SP_ACC + 3] = setpoint.acc_ned_m_s2
        sp[pos.SP_YAWSPEED] = setpoint.yawspeed_rad_s
        inputs = self._inputs
        inputs[IN_Q_SP:IN_Q_SP + 4] = setpoint.q_ned_frd
        inputs[IN_RATE_SP:IN_RATE_SP + 3] = setpoint.rate_frd_rad_s
        inputs[IN_THRUST] = setpoint.thrust
        inputs[IN_DT_S] = dt
        inputs[IN_ROTOR_FORCE_FRD_N:IN_ROTOR_FORCE_FRD_N + 3] = alloc.force_frd_n
        cascade_step(state.nav, inputs, self._params, self._inertia, self._memory, self._out, self._demand)
        alloc.allocate(self._demand)
        unallocated = self._unallocated
        for i in range(3):
            unallocated[i] = self._demand[i] - alloc.achieved[i]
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
