"""What the commander reports: request results, home, vehicle status (read by MAVLink and Zenoh)."""
from __future__ import annotations

from dataclasses import dataclass

from autopilot.commander.checks import Check

# MAV_LANDED_STATE (MAVLink common.xml)
LANDED_STATE_UNDEFINED = 0
LANDED_STATE_ON_GROUND = 1
LANDED_STATE_IN_AIR = 2
LANDED_STATE_TAKEOFF = 3
LANDED_STATE_LANDING = 4

# VehicleStatus.manual_signal (ManualMode.signal_state)
MANUAL_SIGNAL_PRESENT = "present"     # MANUAL_CONTROL within COM_RC_LOSS_T
MANUAL_SIGNAL_MISSING = "missing"     # none yet, or lost: the modes that need it cannot run
MANUAL_SIGNAL_DISABLED = "disabled"   # COM_RC_IN_MODE 4: stick input disabled, nothing needs it
LANDED_STATE_NAMES = {
    LANDED_STATE_UNDEFINED: "undefined",
    LANDED_STATE_ON_GROUND: "on_ground",
    LANDED_STATE_IN_AIR: "in_air",
    LANDED_STATE_TAKEOFF: "takeoff",
    LANDED_STATE_LANDING: "landing",
}


@dataclass(frozen=True)
class Result:
    ok: bool
    reason: str     # the refusal (also sent as STATUSTEXT), or what was done
    temporary: bool = False   # a refusal that may pass later (COMMAND_ACK TEMPORARILY_REJECTED, as PX4's
                              # mode switches to a mode that cannot run now)


@dataclass(frozen=True)
class Home:
    lat_deg: float
    lon_deg: float
    alt_m: float                                # AMSL
    pos_ned_m: tuple[float, float, float]       # in the estimator's local frame


@dataclass(frozen=True)
class OrbitStatus:
    """The orbit flown (MAVLink ORBIT_EXECUTION_STATUS, as PX4's orbit_status)."""
    radius_m: float                 # + clockwise, - counter-clockwise (seen from above)
    lat_deg: float                  # centre
    lon_deg: float
    alt_m: float                    # AMSL, the altitude flown
    yaw_behaviour: int              # ORBIT_YAW_BEHAVIOUR


@dataclass(frozen=True)
class VehicleStatus:
    time_usec: int                  # simulation time of the commander update it describes
    armed: bool
    main_mode: int                  # PX4 custom main mode
    sub_mode: int                   # PX4 custom sub mode (AUTO's, POSCTL.ORBIT's 1, else 0)
    mode_name: str                  # "POSCTL", "AUTO.LOITER", ...
    landed_state: int               # MAV_LANDED_STATE
    ground_contact: bool            # land detector stages
    maybe_landed: bool
    landed: bool
    checks: tuple[Check, ...]       # preflight checks, in report order
    home: Home | None
    failsafe: str | None            # active failsafe in words, None when none
    nav_phase: str                  # navigator task/phase ("idle", "hold", "takeoff", "rtl_return", ...)
    gcs_link_lost: bool             # True after COM_DL_LOSS_T without a GCS heartbeat (once one was seen)
    battery_warning: int = 0        # MAV_BATTERY_CHARGE_STATE the commander holds (rises only while armed;
                                    # 0: no battery), commander/battery_failsafe.py
    terminated: bool = False        # flight termination: motors off, never clears (HEARTBEAT FLIGHT_TERMINATION)
    motor_failure_mask: int = 0     # bit i: motor i (0-based) failed, reported or detected (failure_detector.py)
    manual_signal: str = "missing"  # MANUAL_SIGNAL_*: the manual control signal (commander/manual_mode.py)

    @property
    def landed_state_name(self) -> str:
        return LANDED_STATE_NAMES.get(self.landed_state, str(self.landed_state))

    @property
    def checks_ok(self) -> bool:
        return all(c.ok for c in self.checks)
