"""Parameters of manual control: the stick input (COM_RC_*), its loss (NAV_RCL_ACT) and the manual
modes' stick scaling (MPC_*_MAN*, MC_ACRO_*), PX4 names and v1.14 defaults, each naming its PX4 file.

ManualConfig is the typed snapshot the commander's manual-control logic (manual_mode.py) and the
navigator's manual task (navigator/manual.py) read. It also reads the few position-controller
parameters it shares (MPC_Z_VEL_MAX_UP / _DN, MPC_THR_HOVER, MPC_THR_MAX, MOT_IDLE_U) from the same
table; a table that lacks a name (the commander's DefaultParams in unit tests) gives its default.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from autopilot.control.params import CONTROL_PARAMS
from autopilot.params.definitions import ParamDef

# COM_RC_IN_MODE values (PX4 v1.14 commander_params.c)
RC_IN_RC_ONLY = 0             # RC transmitter only: this stack has none, so MANUAL_CONTROL is ignored
RC_IN_JOYSTICK_ONLY = 1       # MAVLink joystick only (the first source sticks, PX4 ManualControlSelector)
RC_IN_FALLBACK = 2            # RC and joystick with fallback: any source, the latest sample wins
RC_IN_KEEP_FIRST = 3          # RC or joystick, keep the first (PX4 default)
RC_IN_DISABLED = 4            # stick input disabled: no sticks, no RC-loss failsafe

# COM_RCL_EXCEPT bits (PX4 v1.14 commander_params.c): modes in which the RC-loss failsafe is ignored
RCL_EXCEPT_MISSION = 1
RCL_EXCEPT_HOLD = 2           # AUTO.LOITER and AUTO.TAKEOFF
RCL_EXCEPT_OFFBOARD = 4

# COM_RC_OVERRIDE bits (PX4 v1.14 commander_params.c)
OVERRIDE_AUTO = 1
OVERRIDE_OFFBOARD = 2
OVERRIDE_IGNORE_THROTTLE = 4

PARAMS: tuple[ParamDef, ...] = (
    ParamDef("COM_RC_IN_MODE", RC_IN_KEEP_FIRST, "enum", 0, 4,
             "Manual control input source: 0 RC only (none here: MANUAL_CONTROL ignored), 1 joystick only, "
             "2 RC and joystick with fallback (latest source wins), 3 RC or joystick, keep the first, 4 stick "
             "input disabled (PX4 commander_params.c default 3)", is_int=True),
    ParamDef("COM_RC_LOSS_T", 0.5, "s", 0.0, 35.0,
             "Manual control loss timeout: no MANUAL_CONTROL for this long, on the simulation and the wall "
             "clock both, is a loss (PX4 commander_params.c default 0.5 s, ManualControlSelector timeout)"),
    ParamDef("NAV_RCL_ACT", 2, "enum", 0, 6,
             "Manual control loss failsafe action: 0 disabled (a mode that needs the sticks holds), 1 Hold, "
             "2 Return, 3 Land, 5 Terminate (motors off), 6 Disarm (PX4 commander_params.c default 2)",
             is_int=True),
    ParamDef("COM_RCL_EXCEPT", 0, "bitmask", 0, 7,
             "Modes in which manual control loss is ignored: bit 0 Mission, 1 Hold (and Takeoff), 2 Offboard "
             "(PX4 commander_params.c default 0)", is_int=True),
    ParamDef("COM_RC_OVERRIDE", OVERRIDE_AUTO, "bitmask", 0, 7,
             "Stick override: bit 0 in auto modes (not in a battery failsafe), bit 1 in Offboard, bit 2 "
             "ignore the throttle stick; moving a stick more than COM_RC_STICK_OV switches to POSCTL "
             "(PX4 commander_params.c default 1)", is_int=True),
    ParamDef("COM_RC_STICK_OV", 30.0, "%", 5.0, 80.0,
             "Stick override threshold: deflection from where the stick was when the mode began, percent "
             "of half the stick's range (PX4 commander_params.c default 30 %)"),
    ParamDef("MPC_VEL_MANUAL", 10.0, "m/s", 3.0, 20.0,
             "Horizontal velocity at full stick in POSCTL (PX4 multicopter_position_mode_params.yaml "
             "default 10 m/s)"),
    ParamDef("MPC_MAN_TILT_MAX", 35.0, "deg", 0.0, 90.0,
             "Tilt at full stick in ALTCTL, STABILIZED and MANUAL (PX4 mc_pos_control_params.c default 35 deg)"),
    ParamDef("MPC_MAN_Y_MAX", 150.0, "deg/s", 0.0, 400.0,
             "Yaw rate at full yaw stick in the attitude-stabilised manual modes (PX4 mc_pos_control_params.c "
             "default 150 deg/s)"),
    ParamDef("MPC_MANTHR_MIN", 0.08, "norm", 0.0, 1.0,
             "Minimum collective thrust in STABILIZED and MANUAL in the air (0 once landed) (PX4 "
             "mc_pos_control_params.c default 0.08)"),
    ParamDef("MPC_THR_CURVE", 0, "enum", 0, 1,
             "Throttle curve of STABILIZED and MANUAL: 0 mid stick gives MPC_THR_HOVER, 1 linear from "
             "MPC_MANTHR_MIN to MPC_THR_MAX (PX4 mc_pos_control_params.c default 0)", is_int=True),
    ParamDef("MPC_HOLD_DZ", 0.1, "", 0.0, 1.0,
             "Stick deadzone of POSCTL and ALTCTL: inside it a stick counts as centred and the position or "
             "altitude is held (PX4 multicopter_position_mode_params.yaml default 0.1)"),
    ParamDef("MPC_HOLD_MAX_XY", 0.8, "m/s", 0.0, 3.0,
             "POSCTL locks the horizontal position once the sticks are centred and the speed is below this; "
             "0: at once (PX4 multicopter_position_mode_params.yaml default 0.8 m/s)"),
    ParamDef("MPC_HOLD_MAX_Z", 0.6, "m/s", 0.0, 3.0,
             "POSCTL and ALTCTL lock the altitude once the throttle is centred and the vertical speed is below "
             "this; 0: at once (PX4 multicopter_altitude_mode_params.yaml default 0.6 m/s)"),
    ParamDef("MPC_XY_MAN_EXPO", 0.6, "", 0.0, 1.0,
             "Expo of the roll and pitch sticks in POSCTL: 0 linear, 1 cubic (PX4 "
             "multicopter_position_mode_params.yaml default 0.6)"),
    ParamDef("MPC_Z_MAN_EXPO", 0.6, "", 0.0, 1.0,
             "Expo of the throttle stick in POSCTL and ALTCTL (PX4 multicopter_altitude_mode_params.yaml "
             "default 0.6)"),
    ParamDef("MPC_YAW_EXPO", 0.6, "", 0.0, 1.0,
             "Expo of the yaw stick in POSCTL and ALTCTL (PX4 multicopter_altitude_mode_params.yaml default 0.6)"),
    ParamDef("MC_ACRO_R_MAX", 720.0, "deg/s", 0.0, 1800.0,
             "Roll rate at full stick in ACRO (PX4 mc_acro_params.yaml default 720 deg/s)"),
    ParamDef("MC_ACRO_P_MAX", 720.0, "deg/s", 0.0, 1800.0,
             "Pitch rate at full stick in ACRO (PX4 mc_acro_params.yaml default 720 deg/s)"),
    ParamDef("MC_ACRO_Y_MAX", 540.0, "deg/s", 0.0, 1800.0,
             "Yaw rate at full stick in ACRO (PX4 mc_acro_params.yaml default 540 deg/s)"),
    ParamDef("MC_ACRO_EXPO", 0.69, "", 0.0, 1.0,
             "ACRO expo of roll and pitch: 0 linear, 1 cubic (PX4 mc_acro_params.yaml default 0.69)"),
    ParamDef("MC_ACRO_EXPO_Y", 0.69, "", 0.0, 1.0, "ACRO expo of yaw (PX4 mc_acro_params.yaml default 0.69)"),
    ParamDef("MC_ACRO_SUPEXPO", 0.7, "", 0.0, 0.95,
             "ACRO super-expo of roll and pitch (PX4 mc_acro_params.yaml default 0.7)"),
    ParamDef("MC_ACRO_SUPEXPOY", 0.7, "", 0.0, 0.95, "ACRO super-expo of yaw (PX4 mc_acro_params.yaml default 0.7)"),
)

# Read by the manual modes, defined with the position controller (autopilot/control/params.py).
SHARED_PARAM_NAMES: tuple[str, ...] = ("MPC_Z_VEL_MAX_UP", "MPC_Z_VEL_MAX_DN", "MPC_THR_HOVER", "MPC_THR_MAX",
                                       "MOT_IDLE_U")
_DEFAULTS = {d.name: d.default for d in (*PARAMS, *CONTROL_PARAMS) if d in PARAMS or d.name in SHARED_PARAM_NAMES}


@dataclass(frozen=True)
class ManualConfig:
    """Typed snapshot of PARAMS and SHARED_PARAM_NAMES; field names are the lowercase parameter names."""
    com_rc_in_mode: int
    com_rc_loss_t: float
    nav_rcl_act: int
    com_rcl_except: int
    com_rc_override: int
    com_rc_stick_ov: float
    mpc_vel_manual: float
    mpc_man_tilt_max: float
    mpc_man_y_max: float
    mpc_manthr_min: float
    mpc_thr_curve: int
    mpc_hold_dz: float
    mpc_hold_max_xy: float
    mpc_hold_max_z: float
    mpc_xy_man_expo: float
    mpc_z_man_expo: float
    mpc_yaw_expo: float
    mc_acro_r_max: float
    mc_acro_p_max: float
    mc_acro_y_max: float
    mc_acro_expo: float
    mc_acro_expo_y: float
    mc_acro_supexpo: float
    mc_acro_supexpoy: float
    mpc_z_vel_max_up: float
    mpc_z_vel_max_dn: float
    mpc_thr_hover: float
    mpc_thr_max: float
    mot_idle_u: float

    @classmethod
    def from_params(cls, params) -> "ManualConfig":
        """From a parameter table (get(name) -> number); a name it lacks (KeyError) gives the default."""
        values = {}
        for f in fields(cls):
            name = f.name.upper()
            try:
                value = params.get(name)
            except KeyError:
                value = _DEFAULTS[name]
            if value is None:
                value = _DEFAULTS[name]
            values[f.name] = int(value) if f.type in ("int", int) else float(value)
        return cls(**values)

    @classmethod
    def defaults(cls) -> "ManualConfig":
        return cls(**{f.name: (int if f.type in ("int", int) else float)(_DEFAULTS[f.name.upper()])
                      for f in fields(cls)})


NAMES = frozenset(_DEFAULTS)
if {f.name.upper() for f in fields(ManualConfig)} != set(_DEFAULTS):
    raise RuntimeError("ManualConfig fields disagree with PARAMS and SHARED_PARAM_NAMES")
