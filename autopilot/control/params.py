"""Control parameters, PX4 names (mc_pos_control, mc_att_control, mc_rate_control, sensors).

Sources of defaults: PX4-Autopilot multicopter_position_control_gain_params.c,
multicopter_position_control_limits_params.c, mc_att_control_params.yaml,
mc_rate_control_params.yaml, multicopter_takeoff_land_params.yaml.

One deliberate difference from PX4: the body-rate PID (MC_*RATE_*) outputs an angular
acceleration setpoint in rad/s^2 that the stack turns into torque with the airframe inertia,
instead of PX4's torque normalised to the actuator range. The gains therefore have physical
units (P in 1/s: rad/s^2 per rad/s of rate error) and one set fits airframes of any size; their
defaults are this project's, tuned in tests/closed_loop.
"""
from __future__ import annotations

from autopilot.params.definitions import ParamDef


def _rate_axis(axis: str, short: str, p: float, i: float, d: float, int_lim: float) -> tuple[ParamDef, ...]:
    return (
        ParamDef(f"MC_{axis}RATE_P", p, "1/s", 0.0, 200.0,
                 f"{axis.title()} rate P gain: angular acceleration (rad/s^2) per rad/s of rate error"),
        ParamDef(f"MC_{axis}RATE_I", i, "1/s^2", 0.0, 500.0,
                 f"{axis.title()} rate I gain: rad/s^2 per rad of integrated rate error"),
        ParamDef(f"MC_{axis}RATE_D", d, "", 0.0, 5.0,
                 f"{axis.title()} rate D gain on the measured rate derivative (rad/s^2 per rad/s^2)"),
        ParamDef(f"MC_{axis}RATE_FF", 0.0, "1/s", 0.0, 200.0,
                 f"{axis.title()} rate feed-forward: rad/s^2 per rad/s of rate setpoint"),
        ParamDef(f"MC_{short}_INT_LIM", int_lim, "rad/s^2", 0.0, 500.0,
                 f"{axis.title()} rate integrator limit (angular acceleration)"),
    )


CONTROL_PARAMS: tuple[ParamDef, ...] = (
    # --- body-rate PID (angular acceleration units, see the module docstring)
    *_rate_axis("ROLL", "RR", p=20.0, i=20.0, d=0.4, int_lim=30.0),
    *_rate_axis("PITCH", "PR", p=20.0, i=20.0, d=0.4, int_lim=30.0),
    *_rate_axis("YAW", "YR", p=10.0, i=5.0, d=0.0, int_lim=10.0),
    ParamDef("MC_ROLLRATE_MAX", 220.0, "deg/s", 0.0, 1800.0, "Max roll rate of the attitude controller's output; ACRO and offboard body rates "
             "are not limited by it (PX4 mc_att_control AttitudeControl::setRateLimit)"),
    ParamDef("MC_PITCHRATE_MAX", 220.0, "deg/s", 0.0, 1800.0, "Max pitch rate of the attitude controller's output; ACRO and offboard body rates "
             "are not limited by it (PX4 mc_att_control AttitudeControl::setRateLimit)"),
    ParamDef("MC_YAWRATE_MAX", 200.0, "deg/s", 0.0, 1800.0, "Max yaw rate of the attitude controller's output; ACRO and offboard body rates "
             "are not limited by it (PX4 mc_att_control AttitudeControl::setRateLimit)"),
    ParamDef("IMU_GYRO_CUTOFF", 40.0, "Hz", 0.0, 1000.0,
             "Low pass filter cutoff frequency for the gyro used by the rate controller (0 = off)"),
    ParamDef("IMU_DGYRO_CUTOFF", 30.0, "Hz", 0.0, 1000.0,
             "Cutoff frequency for the angular acceleration (D term) filter (0 = off)"),
    # --- attitude P (PX4 units)
    ParamDef("MC_ROLL_P", 6.5, "1/s", 0.0, 12.0, "Roll P gain: rad/s of rate setpoint per rad of error"),
    ParamDef("MC_PITCH_P", 6.5, "1/s", 0.0, 12.0, "Pitch P gain: rad/s of rate setpoint per rad of error"),
    ParamDef("MC_YAW_P", 2.8, "1/s", 0.0, 5.0, "Yaw P gain: rad/s of rate setpoint per rad of error"),
    ParamDef("MC_YAW_WEIGHT", 0.4, "", 0.0, 1.0,
             "Fraction [0,1] deprioritising yaw against roll and pitch in the attitude error"),
    # --- position and velocity (PX4 units and defaults)
    ParamDef("MPC_XY_P", 0.95, "1/s", 0.0, 2.0, "Proportional gain for horizontal position error"),
    ParamDef("MPC_Z_P", 1.0, "1/s", 0.0, 1.5, "Proportional gain for vertical position error"),
    ParamDef("MPC_XY_VEL_P_ACC", 1.8, "1/s", 1.2, 5.0,
             "Horizontal velocity P gain: m/s^2 per m/s of velocity error"),
    ParamDef("MPC_XY_VEL_I_ACC", 0.4, "1/s^2", 0.0, 60.0,
             "Horizontal velocity I gain: m/s^2 per m of integrated velocity error"),
    ParamDef("MPC_XY_VEL_D_ACC", 0.2, "", 0.1, 2.0,
             "Horizontal velocity D gain: m/s^2 per m/s^2 of velocity derivative"),
    ParamDef("MPC_Z_VEL_P_ACC", 4.0, "1/s", 2.0, 15.0, "Vertical velocity P gain: m/s^2 per m/s"),
    ParamDef("MPC_Z_VEL_I_ACC", 2.0, "1/s^2", 0.2, 3.0, "Vertical velocity I gain: m/s^2 per m"),
    ParamDef("MPC_Z_VEL_D_ACC", 0.0, "", 0.0, 2.0, "Vertical velocity D gain: m/s^2 per m/s^2"),
    ParamDef("MPC_VELD_LP", 5.0, "Hz", 0.0, 10.0,
             "Low-pass cutoff of the acceleration the velocity D term acts on (0: unfiltered)"),
    ParamDef("MPC_XY_VEL_MAX", 12.0, "m/s", 0.0, 20.0, "Maximum horizontal velocity"),
    ParamDef("MPC_Z_VEL_MAX_UP", 3.0, "m/s", 0.5, 8.0, "Maximum ascent velocity"),
    ParamDef("MPC_Z_VEL_MAX_DN", 1.5, "m/s", 0.5, 4.0, "Maximum descent velocity"),
    ParamDef("MPC_TILTMAX_AIR", 45.0, "deg", 20.0, 89.0, "Maximum tilt angle in air"),
    ParamDef("MPC_THR_MIN", 0.12, "norm", 0.05, 0.5, "Minimum collective thrust in climb rate controlled modes"),
    ParamDef("MPC_THR_MAX", 1.0, "norm", 0.0, 1.0, "Maximum collective thrust in climb rate controlled modes"),
    ParamDef("MPC_THR_HOVER", 0.5, "norm", 0.1, 0.8,
             "Hover thrust (fraction of the maximum collective thrust); airframes set theirs"),
    ParamDef("MPC_TKO_SPEED", 1.5, "m/s", 1.0, 5.0, "Takeoff climb rate"),
    ParamDef("MPC_LAND_SPEED", 0.7, "m/s", 0.6, 4.0, "Landing descend rate"),
    # --- motors
    ParamDef("MOT_IDLE_U", 0.15, "norm", 0.0, 0.5,
             "Motor command while armed on the ground (fraction of the rotor's maximum speed); project "
             "parameter, PX4 sets idle through each output's minimum value"),
)
