"""Parameters of the commander, the navigator and the land detector (PX4 names and defaults).

Each default names its PX4 source file. The parameter table (autopilot/params/definitions.py) gathers
this module's PARAMS with the other subsystems' tuples; the commander reads them through
CommanderConfig, a typed snapshot refreshed when the table changes.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Protocol

from autopilot.control.params import CONTROL_PARAMS
from autopilot.geofence.params import PARAMS as GEOFENCE_PARAMS
from autopilot.params.definitions import ParamDef

# GCS link loss actions, NAV_DLL_ACT values (PX4 commander_params.c)
DLL_ACT_DISABLED = 0
DLL_ACT_HOLD = 1
DLL_ACT_RTL = 2
DLL_ACT_LAND = 3
DLL_ACT_TERMINATE = 5
DLL_ACT_DISARM = 6

# Offboard loss actions, COM_OBL_RC_ACT values (PX4 commander_params.c, v1.14)
OBL_ACT_POSITION = 0
OBL_ACT_ALTITUDE = 1
OBL_ACT_MANUAL = 2
OBL_ACT_RETURN = 3
OBL_ACT_LAND = 4
OBL_ACT_HOLD = 5
OBL_ACT_TERMINATE = 6
OBL_ACT_DISARM = 7

# Battery failsafe actions, COM_LOW_BAT_ACT values (PX4 commander_params.yaml; failsafe.h LowBatteryAction)
LOW_BAT_ACT_WARNING = 0
LOW_BAT_ACT_RETURN = 1          # deprecated in PX4 (no longer offered), still honoured by its failsafe.cpp
LOW_BAT_ACT_LAND = 2
LOW_BAT_ACT_RETURN_OR_LAND = 3  # Return at the critical level, Land at the emergency level

COMMANDER_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("COM_DISARM_LAND", 2.0, "s", -1.0, 20.0,
             "Time-out for auto disarm after landing; zero or negative disables it "
             "(PX4 commander_params.c default 2 s)"),
    ParamDef("COM_DISARM_PRFLT", 10.0, "s", -1.0, 300.0,
             "Time-out for auto disarm if the vehicle does not take off after arming; zero or "
             "negative disables it (PX4 commander_params.c default 10 s)"),
    ParamDef("COM_DL_LOSS_T", 10, "s", 5, 300,
             "GCS connection loss time threshold, of silence in simulation time and in wall time "
             "both (a live station is never lost at any --speed), counted only after a GCS "
             "heartbeat was once seen (PX4 commander_params.c default 10 s, range 5..300)",
             is_int=True),
    ParamDef("NAV_DLL_ACT", DLL_ACT_DISABLED, "enum", 0, 6,
             "GCS connection loss failsafe action: 0 disabled, 1 Hold, 2 Return, 3 Land, "
             "5 Terminate (motors off), 6 Disarm (PX4 commander_params.c default 0)",
             is_int=True),
    ParamDef("COM_OF_LOSS_T", 1.0, "s", 0.0, 60.0,
             "Offboard loss timeout: OFFBOARD is available while the last offboard setpoint is newer "
             "than this (simulation time); after it, COM_OBL_RC_ACT (PX4 commander_params.c default 1 s, "
             "range 0..60)"),
    ParamDef("COM_OBL_RC_ACT", OBL_ACT_POSITION, "enum", 0, 7,
             "Offboard loss failsafe action: 0 Position, 1 Altitude, 2 Manual, 3 Return, 4 Land, 5 Hold, "
             "6 Terminate (motors off), 7 Disarm; Position, Altitude and Manual fly POSCTL, ALTCTL, STABILIZED "
             "on the sticks, without them PX4's fallback chain ends in Hold (PX4 commander_params.c default 0, "
             "failsafe/failsafe.cpp, failsafe/framework.cpp)",
             is_int=True),
    ParamDef("COM_LOW_BAT_ACT", LOW_BAT_ACT_WARNING, "enum", 0, 3,
             "Battery failsafe action: 0 warning, 2 Land mode at the critical level, 3 Return at the "
             "critical level and Land at the emergency level; 1 (Return at both, deprecated) still acts "
             "(PX4 commander_params.yaml default 0, failsafe.cpp fromBatteryWarningActParam)", is_int=True),
    ParamDef("COM_ARM_BAT_MIN", -1.0, "norm", -1.0, 0.9,
             "Minimum remaining battery fraction for arming; negative: BAT_CRIT_THR is the threshold "
             "(PX4 commander_params.yaml default -1; batteryCheck.cpp)"),
)

NAVIGATOR_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("MIS_TAKEOFF_ALT", 2.5, "m", 0.0, 1000.0,
             "Default takeoff altitude above home (PX4 mission_params.c default 2.5 m)"),
    ParamDef("NAV_MC_ALT_RAD", 0.8, "m", 0.05, 200.0,
             "Multicopter altitude acceptance radius: takeoff is complete within it "
             "(PX4 navigator_params.c default 0.8 m)"),
    ParamDef("NAV_ACC_RAD", 2.0, "m", 0.05, 200.0,
             "Horizontal acceptance radius: a mission waypoint without its own (param2) is reached "
             "within it, and Return ends its cruise phase within it (PX4 multicopter default 2 m, "
             "ROMFS init.d rc.mc_defaults; navigator_params.c has 10 m for all vehicles)"),
    ParamDef("MPC_LAND_ALT1", 10.0, "m", 0.0, 122.0,
             "Height above home below which the descent slows from MPC_Z_V_AUTO_DN toward "
             "MPC_LAND_SPEED (PX4 mc_pos_control_params.c default 10 m)"),
    ParamDef("MPC_LAND_ALT2", 5.0, "m", 0.0, 122.0,
             "Height above home below which the descent rate is MPC_LAND_SPEED "
             "(PX4 mc_pos_control_params.c default 5 m)"),
    ParamDef("MPC_Z_V_AUTO_UP", 3.0, "m/s", 0.5, 8.0,
             "Ascent velocity in autonomous modes, used by Return's climb "
             "(PX4 mc_pos_control_params.c default 3 m/s)"),
    ParamDef("MPC_Z_V_AUTO_DN", 1.5, "m/s", 0.5, 4.0,
             "Descent velocity in autonomous modes above MPC_LAND_ALT1 "
             "(PX4 mc_pos_control_params.c default 1.5 m/s)"),
    ParamDef("MPC_XY_CRUISE", 5.0, "m/s", 3.0, 20.0,
             "Horizontal velocity in autonomous modes (Return, reposition without a speed) "
             "(PX4 mc_pos_control_params.c default 5 m/s)"),
    ParamDef("MPC_ACC_HOR", 3.0, "m/s^2", 2.0, 15.0,
             "Horizontal acceleration of the smoothed paths, and the braking a hold's stopping "
             "point assumes (PX4 multicopter_autonomous_params.yaml default 3 m/s^2)"),
    ParamDef("MPC_ACC_UP_MAX", 4.0, "m/s^2", 2.0, 15.0,
             "Upward acceleration of the smoothed paths "
             "(PX4 multicopter_altitude_mode_params.yaml default 4 m/s^2)"),
    ParamDef("MPC_ACC_DOWN_MAX", 3.0, "m/s^2", 2.0, 15.0,
             "Downward acceleration of the smoothed paths "
             "(PX4 multicopter_altitude_mode_params.yaml default 3 m/s^2)"),
    ParamDef("MPC_JERK_AUTO", 4.0, "m/s^3", 1.0, 80.0,
             "Jerk limit of the smoothed paths in autonomous modes "
             "(PX4 multicopter_autonomous_params.yaml default 4 m/s^3)"),
    ParamDef("MPC_XY_TRAJ_P", 0.5, "", 0.1, 1.0,
             "Fraction of MPC_ACC_HOR used as centripetal acceleration to turn at a waypoint, "
             "which sets the speed there (PX4 multicopter_autonomous_params.yaml default 0.5)"),
    ParamDef("MPC_XY_ERR_MAX", 2.0, "m", 0.0, 10.0,
             "Horizontal lag behind the smoothed path at which the path waits for the vehicle; "
             "its time runs slower below it; 0 disables (PX4 multicopter_autonomous_params.yaml "
             "default 2 m)"),
    ParamDef("MPC_Z_ERR_MAX", 1.0, "m", 0.0, 10.0,
             "Vertical lag behind the smoothed path at which the path waits for the vehicle; "
             "0 disables (PX4 multicopter_autonomous_params.yaml default 1 m)"),
    ParamDef("RTL_RETURN_ALT", 60.0, "m", 0.0, 150.0,
             "Return altitude above home; the vehicle climbs to it unless already higher "
             "(PX4 rtl_params.c default 60 m)"),
    ParamDef("RTL_DESCEND_ALT", 30.0, "m", 2.0, 100.0,
             "Return loiter altitude above home: descend to it over home, wait RTL_LAND_DELAY, "
             "then land (PX4 rtl_params.c default 30 m)"),
    ParamDef("RTL_LAND_DELAY", 0.0, "s", -1.0, 300.0,
             "Delay at RTL_DESCEND_ALT before landing; -1 loiters there until another mode is "
             "chosen (PX4 rtl_params.c default 0 s)"),
    ParamDef("RTL_MIN_DIST", 10.0, "m", 0.5, 100.0,
             "Horizontal radius around home within which Return does not climb: it returns at "
             "its current altitude (PX4 rtl_params.c default 10 m)"),
)

MISSION_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("MIS_DIST_1WP", 900.0, "m", 0.0, 10000.0,
             "Maximal horizontal distance from home to the first waypoint: farther, the mission "
             "is not started; 0 disables the check (PX4 v1.14 mission_params.c default 900 m)"),
    ParamDef("MIS_TKO_LAND_REQ", 0, "enum", 0, 4,
             "Mission takeoff/landing required: 0 no, 1 takeoff, 2 landing, 3 both, 4 both or "
             "neither (PX4 mission_params.c default 0)", is_int=True),
)

# The orbit task (MAV_CMD_DO_ORBIT, autopilot/navigator/orbit.py).
ORBIT_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("MC_ORBIT_RAD_MAX", 1000.0, "m", 1.0, 10000.0,
             "Maximum radius of an orbit; a larger one is refused "
             "(PX4 flight_task_orbit_params.yaml default 1000 m)"),
    ParamDef("MC_ORBIT_YAW_MOD", 0, "enum", 0, 4,
             "Yaw behaviour of an orbit that does not give one: 0 front to circle centre, 1 hold "
             "initial heading, 2 uncontrolled, 3 front tangent to circle, 4 RC controlled (no RC "
             "here: uncontrolled) (PX4 flight_task_orbit_params.yaml default 0)", is_int=True),
)

LAND_DETECTOR_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("LNDMC_TRIG_TIME", 1.0, "s", 0.1, 10.0,
             "Total time through the three land detection stages, one third each "
             "(PX4 land_detector_params_mc.c default 1 s)"),
    ParamDef("LNDMC_Z_VEL_MAX", 0.25, "m/s", 0.0, 5.0,
             "Vertical speed below which the vehicle may be landed "
             "(PX4 land_detector_params_mc.c default 0.25 m/s)"),
    ParamDef("LNDMC_XY_VEL_MAX", 1.5, "m/s", 0.0, 10.0,
             "Horizontal speed below which the vehicle may be landed "
             "(PX4 land_detector_params_mc.c default 1.5 m/s)"),
    ParamDef("LNDMC_ROT_MAX", 20.0, "deg/s", 0.0, 360.0,
             "Roll/pitch rate norm below which the vehicle may be landed "
             "(PX4 land_detector_params_mc.c default 20 deg/s)"),
    ParamDef("LNDMC_FFALL_THR", 2.0, "m/s^2", 0.1, 10.0,
             "Specific force norm below which the vehicle is in free fall "
             "(PX4 land_detector_params_mc.c default 2 m/s^2)"),
    ParamDef("LNDMC_FFALL_TTRI", 0.3, "s", 0.02, 5.0,
             "Time free-fall conditions must hold before free fall is declared "
             "(PX4 land_detector_params_mc.c default 0.3 s)"),
)

# Motor failure actions, COM_ACT_FAIL_ACT values (PX4 commander_params.yaml, actuator_failure_failsafe_mode)
ACT_FAIL_WARN = 0
ACT_FAIL_HOLD = 1
ACT_FAIL_LAND = 2
ACT_FAIL_RETURN = 3
ACT_FAIL_TERMINATE = 4
CA_FAILURE_IGNORE = 0           # CA_FAILURE_MODE (PX4 control_allocator module.yaml)
CA_FAILURE_REMOVE_MOTOR = 1
CBRK_FLIGHTTERM_KEY = 121212    # PX4 circuit_breaker.h CBRK_FLIGHTTERM_KEY: this value blocks termination

# The attitude limits of PX4's failure detector, which also block arming ("Preflight Fail:
# Attitude failure (roll)", PX4 HealthAndArmingChecks failureDetectorCheck).
FAILURE_DETECTOR_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("FD_FAIL_R", 60, "deg", 0, 180,
             "Maximum roll angle: beyond it arming is refused (attitude failure); 0 disables the "
             "check (PX4 failure_detector_params.c default 60 deg)", is_int=True),
    ParamDef("FD_FAIL_P", 60, "deg", 0, 180,
             "Maximum pitch angle: beyond it arming is refused (attitude failure); 0 disables the "
             "check (PX4 failure_detector_params.c default 60 deg)", is_int=True),
    ParamDef("FD_FAIL_R_TTRI", 0.3, "s", 0.02, 5.0,
             "Roll failure trigger time: |roll| beyond FD_FAIL_R this long in flight is an attitude "
             "failure (PX4 failure_detector_params.c default 0.3 s, range 0.02..5)"),
    ParamDef("FD_FAIL_P_TTRI", 0.3, "s", 0.02, 5.0,
             "Pitch failure trigger time: |pitch| beyond FD_FAIL_P this long in flight is an attitude "
             "failure (PX4 failure_detector_params.c default 0.3 s, range 0.02..5)"),
    ParamDef("CBRK_FLIGHTTERM", CBRK_FLIGHTTERM_KEY, "", 0, CBRK_FLIGHTTERM_KEY,
             "Circuit breaker for flight termination: 121212 (the default) blocks the termination an "
             "attitude failure asks for (a warning only); any other value allows it (PX4 "
             "circuit_breaker_params.c default 121212; failsafe.cpp)", is_int=True),
    ParamDef("FD_ACT_EN", 1, "", 0, 1,
             "Enable the actuator (motor) failure check: the motors reported stopped and those the "
             "model-based detector names (PX4 failure_detector_params.c default 1)", is_int=True),
    ParamDef("FD_MOT_RES_THR", 0.2, "norm", 0.05, 1.0,
             "Model-based motor failure detector (not a PX4 parameter; PX4 uses the ESC current): the "
             "thrust fraction of a motor the gyro says is missing, beyond which the motor is suspect "
             "(commander/motor_failure_detector.py)"),
    ParamDef("FD_MOT_RES_TTRI", 0.2, "s", 0.02, 5.0,
             "Model-based motor failure detector (not a PX4 parameter): how long a motor must stay "
             "suspect before it is named failed"),
)

FAILSAFE_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("COM_POS_FS_DELAY", 1, "s", 1, 100,
             "Delay after the loss of the horizontal position before the position failsafe (Descend) "
             "is triggered (PX4 commander_params.c default 1 s, range 1..100)", is_int=True),
    ParamDef("COM_ACT_FAIL_ACT", ACT_FAIL_WARN, "enum", 0, 4,
             "Motor failure failsafe action: 0 warning only, 1 Hold, 2 Land, 3 Return, 4 Terminate "
             "(PX4 commander_params.yaml default 0; failsafe.cpp fromActuatorFailureActParam)", is_int=True),
    ParamDef("CA_FAILURE_MODE", CA_FAILURE_IGNORE, "enum", 0, 1,
             "Control allocation on a motor failure: 0 ignore, 1 remove the failed motor from the "
             "effectiveness (PX4 control_allocator module.yaml default 0; ControlAllocator.cpp)", is_int=True),
)

PARAMS: tuple[ParamDef, ...] = (COMMANDER_PARAMS + NAVIGATOR_PARAMS + MISSION_PARAMS + LAND_DETECTOR_PARAMS
                                + FAILURE_DETECTOR_PARAMS + FAILSAFE_PARAMS + ORBIT_PARAMS)

# Read by the navigator but defined with the position controller (autopilot/control/params.py).
BORROWED_PARAM_NAMES: tuple[str, ...] = ("MPC_TKO_SPEED", "MPC_LAND_SPEED", "MPC_XY_VEL_MAX")


class ParamReader(Protocol):
    def get(self, name: str) -> float: ...


@dataclass(frozen=True)
class CommanderConfig:
    """Typed snapshot of PARAMS; field names are the lowercase parameter names."""
    com_disarm_land: float
    com_disarm_prflt: float
    com_dl_loss_t: int
    nav_dll_act: int
    com_of_loss_t: float
    com_obl_rc_act: int
    com_low_bat_act: int
    com_arm_bat_min: float
    mis_takeoff_alt: float
    nav_mc_alt_rad: float
    nav_acc_rad: float
    mpc_tko_speed: float
    mpc_land_speed: float
    mpc_land_alt1: float
    mpc_land_alt2: float
    mpc_z_v_auto_up: float
    mpc_z_v_auto_dn: float
    mpc_xy_cruise: float
    mpc_xy_vel_max: float
    mpc_acc_hor: float
    mpc_acc_up_max: float
    mpc_acc_down_max: float
    mpc_jerk_auto: float
    mpc_xy_traj_p: float
    mpc_xy_err_max: float
    mpc_z_err_max: float
    rtl_return_alt: float
    rtl_descend_alt: float
    rtl_land_delay: float
    rtl_min_dist: float
    mis_dist_1wp: float
    mis_tko_land_req: int
    lndmc_trig_time: float
    lndmc_z_vel_max: float
    lndmc_xy_vel_max: float
    lndmc_rot_max: float
    lndmc_ffall_thr: float
    lndmc_ffall_ttri: float
    fd_fail_r: int
    fd_fail_p: int
    fd_fail_r_ttri: float
    fd_fail_p_ttri: float
    cbrk_flightterm: int
    fd_act_en: int
    fd_mot_res_thr: float
    fd_mot_res_ttri: float
    com_pos_fs_delay: int
    com_act_fail_act: int
    ca_failure_mode: int
    mc_orbit_rad_max: float
    mc_orbit_yaw_mod: int
    mpc_xy_vel_max: float

    @classmethod
    def from_params(cls, params: ParamReader) -> "CommanderConfig":
        """Read every field from a parameter table (anything with get(name) -> number)."""
        values = {}
        for f in fields(cls):
            value = params.get(f.name.upper())
            values[f.name] = int(value) if f.type in ("int", int) else float(value)
        return cls(**values)

    @classmethod
    def defaults(cls) -> "CommanderConfig":
        return cls.from_params(DefaultParams())


class DefaultParams:
    """A read-only table of the defaults of PARAMS, the borrowed parameters and the geofence's
    (the commander's geofence failsafe reads them; tests, tools)."""

    def __init__(self, overrides: dict[str, float] | None = None) -> None:
        borrowed = {d.name: d.default for d in CONTROL_PARAMS if d.name in BORROWED_PARAM_NAMES}
        geofence = {d.name: d.default for d in GEOFENCE_PARAMS}
        self._values = {**{d.name: d.default for d in PARAMS}, **borrowed, **geofence}
        for name, value in (overrides or {}).items():
            if name not in self._values:
                raise KeyError(f"unknown commander parameter {name!r}")
            self._values[name] = value

    def get(self, name: str) -> float:
        return self._values[name]


_names = [d.name for d in PARAMS]
if len(_names) != len(set(_names)):
    raise RuntimeError(f"duplicate parameter names in commander_params: {_names}")
if {f.name.upper() for f in fields(CommanderConfig)} != set(_names) | set(BORROWED_PARAM_NAMES):
    raise RuntimeError("CommanderConfig fields disagree with PARAMS and BORROWED_PARAM_NAMES")
