"""What the control cascade and the allocation did this iteration (for telemetry and the
commander's land detector). FlightCore.outputs builds a snapshot on request."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class ControlOutputs:
    t_us: int
    mode: str                       # "disarmed", "idle" (armed on ground) or "flying"
    vel_sp_ned_m_s: np.ndarray      # (3,) velocity setpoint after the position loop and limits
    accel_sp_ned_m_s2: np.ndarray   # (3,) acceleration setpoint from the velocity PID
    thrust_sp_ned: np.ndarray       # (3,) thrust vector, normalised (1 = all rotors at w_max)
    q_sp_ned_frd: np.ndarray        # (4,) attitude setpoint [w, x, y, z]
    roll_sp_rad: float
    pitch_sp_rad: float
    yaw_sp_rad: float
    rate_sp_frd_rad_s: np.ndarray   # (3,) body-rate setpoint
    torque_sp_frd_nm: np.ndarray    # (3,) demanded torque
    thrust_sp_n: float              # demanded collective thrust along body -z, N
    collective_thrust: float        # demanded collective thrust, normalised [0, 1]
    torque_achieved_frd_nm: np.ndarray  # (3,) what the allocated actuators produce (model)
    thrust_achieved_n: float
    motor_u: np.ndarray             # (n_rotors,) in [0, 1]: rotor speed command / w_max
    servo_u: np.ndarray             # (n_servos,) in [-1, 1] over the servo's [min, max] angle
    saturated_roll_pitch: bool      # roll/pitch torque had to be reduced
    saturated_yaw: bool             # yaw torque had to be reduced
    saturated_thrust: bool          # collective thrust had to be shifted
    thrust_at_min: bool             # collective thrust at MPC_THR_MIN (a land-detector input)
