"""Parameters of the geofence and of its breach prediction (PX4 names and defaults).

GEOFENCE_PARAMS are PX4's navigator geofence parameters; BRAKING_PARAMS are PX4 position
controller limits that its breach prediction reads (this autopilot's cascade does not use them;
its navigator brakes at the fixed MPC_ACC_HOR default, autopilot/navigator/carrot.py). The
parameter table (autopilot/params/definitions.py) gathers PARAMS; GeofenceConfig is the typed
snapshot the geofence failsafe reads.
"""
from __future__ import annotations

from dataclasses import dataclass

from autopilot.geofence.braking import (
    BrakingLimits, min_horizontal_fence_distance_m, min_vertical_fence_distance_m,
)
from autopilot.params.definitions import ParamDef

# GF_ACTION values (PX4 src/modules/navigator/geofence_params.yaml)
GF_ACTION_NONE = 0
GF_ACTION_WARN = 1
GF_ACTION_HOLD = 2
GF_ACTION_RTL = 3
GF_ACTION_TERMINATE = 4
GF_ACTION_LAND = 5

GEOFENCE_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("GF_ACTION", GF_ACTION_HOLD, "enum", 0, 5,
             "Geofence violation action: 0 none, 1 warning, 2 Hold mode, 3 Return mode, 4 terminate "
             "(motors off), 5 Land mode (PX4 geofence_params.yaml default 2)", is_int=True),
    ParamDef("GF_MAX_HOR_DIST", 0.0, "m", 0.0, 10000.0,
             "Maximum horizontal distance from home before the geofence action; 0 disables it "
             "(PX4 geofence_params.yaml default 0)"),
    ParamDef("GF_MAX_VER_DIST", 0.0, "m", 0.0, 10000.0,
             "Maximum height above home before the geofence action; 0 disables it "
             "(PX4 geofence_params.yaml default 0)"),
    ParamDef("GF_PREDICT", 0, "bool", 0, 1,
             "Pre-emptive geofence triggering: check where the vehicle would stop braking from its "
             "velocity (MPC_ACC_HOR, MPC_JERK_AUTO) instead of where it is (PX4 geofence_params.c "
             "default 0 since v1.14, pull request 21875; 1 in v1.12 and v1.13)", is_int=True),
)

# The prediction also reads MPC_ACC_HOR, MPC_JERK_AUTO, MPC_ACC_UP_MAX and MPC_ACC_DOWN_MAX, the
# smooth paths' limits, defined with the navigator's parameters (autopilot/commander/params.py).
BRAKING_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("MPC_ACC_HOR_MAX", 5.0, "m/s^2", 2.0, 15.0,
             "Maximum horizontal acceleration; the geofence prediction assumes the vehicle still "
             "accelerates at it when braking starts (PX4 multicopter_position_mode_params.yaml default 5 m/s^2)"),
)

PARAMS: tuple[ParamDef, ...] = GEOFENCE_PARAMS + BRAKING_PARAMS


@dataclass(frozen=True)
class GeofenceConfig:
    action: int                    # GF_ACTION
    max_hor_dist_m: float          # GF_MAX_HOR_DIST, 0 = off
    max_ver_dist_m: float          # GF_MAX_VER_DIST, 0 = off
    predict: bool                  # GF_PREDICT
    braking: BrakingLimits
    min_hor_fence_dist_m: float    # how far inside the fence a breach hold stops (PX4 2x standstill braking)
    min_ver_fence_dist_m: float

    @classmethod
    def from_params(cls, params, check_period_s: float) -> "GeofenceConfig":
        """From a parameter table (get(name) -> number); check_period_s: how often it is checked."""
        braking = BrakingLimits(
            acc_hor_m_s2=float(params.get("MPC_ACC_HOR")), acc_hor_max_m_s2=float(params.get("MPC_ACC_HOR_MAX")),
            jerk_m_s3=float(params.get("MPC_JERK_AUTO")), acc_up_m_s2=float(params.get("MPC_ACC_UP_MAX")),
            acc_down_m_s2=float(params.get("MPC_ACC_DOWN_MAX")), check_period_s=check_period_s)
        return cls(action=int(params.get("GF_ACTION")), max_hor_dist_m=float(params.get("GF_MAX_HOR_DIST")),
                   max_ver_dist_m=float(params.get("GF_MAX_VER_DIST")), predict=bool(int(params.get("GF_PREDICT"))),
                   braking=braking, min_hor_fence_dist_m=min_horizontal_fence_distance_m(braking),
                   min_ver_fence_dist_m=min_vertical_fence_distance_m(braking))


PARAM_NAMES = frozenset(d.name for d in PARAMS)
