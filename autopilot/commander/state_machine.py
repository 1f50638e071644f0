"""Commander: arming, PX4 flight modes, landed state, auto-disarm and failsafes (decided in failsafes.py).

    cmd = Commander(core, params, navigator, events, plans=None, mission_progress=None, battery=None)
                                  # plans: the fence / rally plan source; battery: the Battery model
    cmd.update(t_us)              # once per HIL_SENSOR, after core.on_sensor
    cmd.setpoint                  # what core.control flies this iteration
    cmd.request_arm(force) / request_disarm(force) / request_mode(main, sub) /
    request_takeoff(alt_amsl_m) / request_takeoff_above_home(height_m) / request_land() /
    request_rtl() / request_hold() / request_reposition(lat, lon, alt_amsl_m, speed, yaw) /
    request_mission(first_seq) / request_change_speed(speed) /
    request_orbit(radius, speed, yaw_behaviour, lat, lon, alt) -> Result
    cmd.note_gcs_heartbeat(t_us); cmd.note_gps_fix(t_us, fix_type); cmd.status; cmd.orbit_status
    cmd.note_offboard_setpoint(setpoint, t_us)   # each offboard setpoint, its arrival (OFFBOARD: offboard_mode.py)
    cmd.note_manual_control(sticks, t_us, source) -> bool   # each MANUAL_CONTROL (the manual modes: manual_mode.py)

All times are simulation time (HIL_SENSOR time_usec, integer microseconds): a run at 50x real
time behaves exactly like one at 1x. Every mode change, refusal and failsafe goes to the
EventBus (the MAVLink side turns events into STATUSTEXT). Behaviour follows PX4 where PX4 has
one (see docs/commander.md). The geofence failsafe decides in geofence_failsafe.py, the battery
failsafe and arming check in battery_failsafe.py; Return goes to the closest rally point when it
is nearer than home (autopilot/navigator/rally.py).
"""
from __future__ import annotations

import logging
import math
import time
from typing import Callable

from autopilot import events as ev
from autopilot.commander import failsafes
from autopilot.commander.battery_failsafe import FAILSAFE_TEXTS as BATTERY_FAILSAFES, BatteryFailsafe
from autopilot.commander import position_loss
from autopilot.commander.failure_detector import FailureDetector
from autopilot.commander.failure_handling import MOTOR_FAILSAFE, FailureReactions
from autopilot.commander.failure_reaction import ImuLossWatch
from autopilot.commander.motor_failure_detector import MotorFailureDetector
from autopilot.commander.checks import AttitudeLimits, first_failure, preflight_checks, refusal_text
from autopilot.commander.geofence_failsafe import WARN, GeofenceFailsafe, GeofenceResponse
from autopilot.commander.plan_follower import PlanFollower
from autopilot.commander.params import (
    DLL_ACT_DISABLED, DLL_ACT_HOLD, BORROWED_PARAM_NAMES, PARAMS, CommanderConfig,
)
from autopilot.commander.status import (
    LANDED_STATE_IN_AIR, LANDED_STATE_LANDING, LANDED_STATE_ON_GROUND, LANDED_STATE_TAKEOFF, Home,
    Result, VehicleStatus,
)
from autopilot.commander.landing_detector import LandDetector, ThrustModel
from autopilot.commander import manual_mode
from autopilot.commander.manual_mode import MANUAL_MODES, ManualMode
from autopilot.commander.mission_mode import MISSION_TYPE, MissionMode
from autopilot.commander import offboard_loss
from autopilot.commander.offboard_mode import LOST, OFFBOARD_MODE, REGAINED, SWITCH_REFUSED, OffboardMode
from autopilot.commander.orbit_request import describe as describe_orbit, resolve_orbit
from autopilot.commander.px4_modes import (
    MAIN_AUTO, MAIN_POSCTL, SUB_AUTO_LAND, SUB_AUTO_LOITER, SUB_AUTO_MISSION, SUB_AUTO_RTL, SUB_AUTO_TAKEOFF,
    SUB_POSCTL_ORBIT,
    mode_name,
)
from autopilot.commander.status import OrbitStatus
from autopilot.commander.takeoff_altitude import takeoff_target
from autopilot.geofence.plan_items import MISSION_TYPE_RALLY
from autopilot.navigator.descend import DESCEND
from autopilot.navigator.cruise_speed import cruise_speed_problem, is_default_request
from autopilot.navigator.mission import MISSION_TAKEOFF
from autopilot.navigator.navigator import Navigator
from autopilot.navigator.rally import NO_RALLY_POINTS, RallyError, rally_points
from contract.physical_constants import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2

_log = logging.getLogger("autopilot.commander")  # the name log lines have always carried

# Modes this autopilot flies; everything else is refused by name.
SUPPORTED_MODES = frozenset({
    (MAIN_POSCTL, 0),
    (MAIN_AUTO, SUB_AUTO_TAKEOFF),
    (MAIN_AUTO, SUB_AUTO_LOITER),
    (MAIN_AUTO, SUB_AUTO_RTL),
    (MAIN_AUTO, SUB_AUTO_LAND),
    (MAIN_AUTO, SUB_AUTO_MISSION),
    OFFBOARD_MODE,
}) | MANUAL_MODES
MISSION_MODE = (MAIN_AUTO, SUB_AUTO_MISSION)
ORBIT_MODE = (MAIN_POSCTL, SUB_POSCTL_ORBIT)   # entered by MAV_CMD_DO_ORBIT only (PX4 NAVIGATION_STATE_ORBIT)
# Modes that refuse arming ("Mode prevents arming", PX4 docs for Land and Return modes).
MODES_PREVENTING_ARMING = frozenset({(MAIN_AUTO, SUB_AUTO_RTL), (MAIN_AUTO, SUB_AUTO_LAND)})
# After an auto-disarm on landing in these modes the commander switches to Hold
# (PX4-Autopilot pull request 19720, "Switch mode after autonomous disarm").
MODES_LEFT_AFTER_LANDING = MODES_PREVENTING_ARMING
INITIAL_MODE = (MAIN_AUTO, SUB_AUTO_LOITER)   # Hold: an RC-less vehicle boots into it
CHECKS_REFRESH_US = 100_000                    # status checks recomputed at most at 10 Hz (sim time)
# The commander, land detector and navigator step at 50 Hz of sim time, as PX4's land detector
# (LAND_DETECTOR_UPDATE_RATE 50 Hz); between steps the setpoint stays what the last step set.
UPDATE_PERIOD_US = 20_000
_LANDED_SINCE_NONE = -1
GCS_LINK_FAILSAFE = "GCS link lost"            # VehicleStatus.failsafe while the link is lost (armed, flying)
GEOFENCE_FAILSAFE = "Geofence breach"          # VehicleStatus.failsafe while a geofence action runs
OFFBOARD_FAILSAFE = "Offboard signal lost"     # ... while the offboard-loss fallback flies
MANUAL_CONTROL_FAILSAFE = "Manual control lost"  # ... while the manual control signal is lost (armed, flying)
RESPONSE_ANNOUNCEMENTS = {**failsafes.ANNOUNCEMENTS, **offboard_loss.ANNOUNCEMENTS}   # "Failsafe: <cause>, <this>"


class Commander(FailureReactions):
    def __init__(self, core, params, navigator: Navigator, events: ev.EventBus, plans=None,
                 mission_progress=None, wall_clock: Callable[[], float] = time.monotonic,
                 battery=None) -> None:
        """plans: the plan source (PlanStore: get(mission_type) -> plan, subscribe(callback)) the
        mission, the fence and the rally points come from; None: none of them (GF_MAX_HOR_DIST /
        GF_MAX_VER_DIST still apply, AUTO.MISSION is refused). mission_progress: the
        MissionProgress shared with the MAVLink side (None: AUTO.MISSION is refused).
        wall_clock: monotonic seconds, for the GCS link watch only (failsafes.GcsLinkWatch).
        battery: the Battery model the battery failsafe and arming check read (None: no battery)."""
        self._core = core
        self._params = params
        self._nav = navigator
        self._events = events
        self._config = CommanderConfig.from_params(params)
        self._config_dirty = False
        if hasattr(params, "subscribe"):
            params.subscribe(self._on_param_change)
        self._land = LandDetector(self._config)
        self._nav.apply_config(self._config)
        self._thrust_model = self._read_thrust_model()

        self._t_us = 0
        self._next_step_us = 0
        self.armed = False
        self.main_mode, self.sub_mode = INITIAL_MODE
        self._armed_at_us = 0
        self._took_off = False
        self._landed_since_us = _LANDED_SINCE_NONE
        self._home: Home | None = None
        self._gps_fix_type = -1
        self._gps_fix_t_us = -1
        self._gcs_link = failsafes.GcsLinkWatch(wall_clock)
        self._failsafe: str | None = None
        self._checks = preflight_checks(None, -1, -1, False)
        self._checks_t_us = -CHECKS_REFRESH_US
        self._status: VehicleStatus | None = None
        self._geofence = GeofenceFailsafe(params, plans, self._emit, UPDATE_PERIOD_US / 1e6)
        self._battery_failsafe = BatteryFailsafe(battery)
        self._rally_plan = PlanFollower(plans, MISSION_TYPE_RALLY)
        self._nav.start_hold((math.nan,) * 3, (0.0,) * 3, math.nan)
        self._mission = MissionMode(plans, mission_progress)
        self._offboard = OffboardMode()
        self._position_loss = position_loss.PositionLossFailsafe()
        self._fd = FailureDetector()
        alloc = core.allocator
        self._motor_detector = MotorFailureDetector(alloc.effectiveness()[0:3, :alloc.n_rotors],
                                                    core.airframe.inertia_frd_kg_m2)
        self._reported_motor_mask = 0
        self._attitude_failed = False
        self._imu_loss = ImuLossWatch()
        self.terminated = False
        self._manual = ManualMode(params, wall_clock)
        if plans is not None:
            plans.subscribe(self._on_plan_change)
        if mission_progress is not None:
            mission_progress.subscribe_jumps(self._on_mission_jump)

    # ------------------------------------------------------------------ inputs
    def note_gcs_heartbeat(self, t_us: int | None = None) -> None:
        """A heartbeat from a ground station or API client.

        Stamped with the commander's own time (the last update's simulation time), not t_us:
        heartbeats also arrive while the simulation is paused; and with the wall clock: the
        GCS-loss timeout needs COM_DL_LOSS_T of silence on both (failsafes.GcsLinkWatch). t_us is
        accepted for the interface contract and ignored.
        """
        if self._gcs_link.heartbeat(self._t_us):
            self._end_failsafe((GCS_LINK_FAILSAFE,), True)
            self._status = None
            self._emit(ev.INFO, "GCS link regained", "failsafe")

    def note_offboard_setpoint(self, setpoint, t_us: int) -> None:
        """An offboard setpoint (commander/offboard_signal.OffboardSetpoint) from the MAVLink side
        at the vehicle's time t_us (flight time: it stands still while the simulation does, so a
        stream cannot time out during an outage)."""
        self._offboard.signal.note(setpoint, int(t_us))

    def note_motor_failures(self, mask: int) -> None:
        """The motors the ESC reports say are stopped (bit i: motor i, 0-based; an injected motor
        failure is reported so, as PX4's FailureDetector carries it in motor_failure_mask)."""
        self._reported_motor_mask = int(mask)
    def note_manual_control(self, sticks, t_us: int, source) -> bool:
        """Sticks (commander/manual_signal.ManualSticks) from a MANUAL_CONTROL at the vehicle's time t_us;
        source names the sender (link and ids). False when COM_RC_IN_MODE does not take them."""
        return self._manual.note(sticks, int(t_us), source)

    def note_gps_fix(self, t_us: int, fix_type: int) -> None:
        """Fix type of each HIL_GPS (for the 'GPS fix' preflight check)."""
        self._gps_fix_type = int(fix_type)
        self._gps_fix_t_us = int(t_us)

    def apply_params(self) -> None:
        """Re-read the commander parameters (automatic when the table has subscribe())."""
        self._config = CommanderConfig.from_params(self._params)
        self._land.apply_config(self._config)
        self._nav.apply_config(self._config)
        self._thrust_model = self._read_thrust_model()
        self._config_dirty = False

    # ------------------------------------------------------------------ outputs
    @property
    def setpoint(self):
        return self._nav.setpoint

    @property
    def config(self) -> CommanderConfig:
        """The parameters in effect: a change the table has echoed applies to the very next
        request (a MAVSDK set_takeoff_altitude, then arm and takeoff in the same poll), not
        only from the next commander step."""
        if self._config_dirty:
            self.apply_params()
        return self._config

    @property
    def outputs_enabled(self) -> bool:
        """Whether the motors may run: armed and not terminated (a termination cuts them, PX4
        actuator_armed.force_failsafe, while the vehicle still counts as armed)."""
        return self.armed and not self.terminated

    @property
    def failure_detector(self) -> FailureDetector:
        return self._fd

    @property
    def motor_failure_detector(self) -> MotorFailureDetector:
        """The model-based detector (its residual and missing fractions, for telemetry and tests)."""
        return self._motor_detector

    @property
    def landed(self) -> bool:
        return self._land.landed

    @property
    def mode_name(self) -> str:
        """PX4's name of the mode flown; TERMINATION after a flight termination (PX4 sends it as
        custom main mode MANUAL) and DESCEND while Descend flies (sent as AUTO.LAND)."""
        if self.terminated:
            return "TERMINATION"
        if self._nav.phase == DESCEND and (self.main_mode, self.sub_mode) == (MAIN_AUTO, SUB_AUTO_LAND):
            return "DESCEND"
        return mode_name(self.main_mode, self.sub_mode)

    @property
    def home(self) -> Home | None:
        return self._home

    @property
    def landed_state(self) -> int:
        if self._land.landed:
            return LANDED_STATE_ON_GROUND
        if (self.main_mode, self.sub_mode) == (MAIN_AUTO, SUB_AUTO_TAKEOFF) or self._nav.phase == MISSION_TAKEOFF:
            return LANDED_STATE_TAKEOFF
        if self._nav.is_landing:
            return LANDED_STATE_LANDING
        return LANDED_STATE_IN_AIR

    @property
    def status(self) -> VehicleStatus:
        if self._status is None:
            if self._t_us - self._checks_t_us >= CHECKS_REFRESH_US:
                self._refresh_checks()
            self._status = VehicleStatus(
                time_usec=self._t_us, armed=self.armed, main_mode=self.main_mode,
                sub_mode=self.sub_mode, mode_name=self.mode_name, landed_state=self.landed_state,
                ground_contact=self._land.ground_contact, maybe_landed=self._land.maybe_landed,
                landed=self._land.landed, checks=self._checks, home=self._home,
                failsafe=self._failsafe, nav_phase=self._nav.phase, gcs_link_lost=self._gcs_link.lost,
                battery_warning=self._battery_failsafe.level, manual_signal=self._manual.signal_state(self._t_us),
                terminated=self.terminated, motor_failure_mask=self._fd.motor_failure_mask)
        return self._status

    # ------------------------------------------------------------------ the iteration
    def update(self, t_us: int) -> None:
        """Call once per HIL_SENSOR at simulation time t_us (after core.on_sensor); the
        commander steps when UPDATE_PERIOD_US has passed since its last step."""
        t_us = int(t_us)
        if self._next_step_us <= t_us or t_us < self._t_us:
            self._next_step_us = t_us + UPDATE_PERIOD_US
            self._step(t_us)

    def _step(self, t_us: int) -> None:
        self._t_us = t_us
        self._status = None
        if self._config_dirty:
            self.apply_params()
        est = self._core.state
        self._update_land_detector(t_us, est)
        self._core.set_in_air(self.armed and not self._land.landed)
        self._check_failure_detector(t_us, est)
        if self.terminated:
            self._check_auto_disarm(t_us)
            self._nav.start_idle()
            self._nav.update(t_us, False, est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad, self._home_ned(), True,
                             True, True)
            return
        self._check_position_loss(t_us, est)
        self._update_home(est)
        self._check_auto_disarm(t_us)
        self._check_gcs_link(t_us, est)
        self._check_offboard(t_us, est)
        self._check_manual_control(t_us, est)
        self._refresh_rally_points(est)
        self._check_geofence(est)
        self._check_battery()
        if self._nav.phase == "takeoff" and self._nav.takeoff_done:
            self._finish_takeoff(est)
        self._nav.update(t_us, self.armed, est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad, self._home_ned(),
                         self._land.landed, self._land.ground_contact, self._land.maybe_landed)
        if self._nav.in_mission and self._nav.mission.requests:
            self._run_mission_requests(est)

    # ------------------------------------------------------------------ requests
    def request_arm(self, force: bool = False) -> Result:
        if self.armed:
            return Result(True, "already armed")
        if self.terminated:
            return self._refuse("Arming denied: flight terminated (restart required)", ev.CRITICAL)
        if not force:
            mode = (self.main_mode, self.sub_mode)
            if mode in MODES_PREVENTING_ARMING:
                return self._refuse(f"Arming denied: mode {self.mode_name} does not allow arming",
                                    ev.CRITICAL)
            self._refresh_checks()
            failing = first_failure(self._checks)
            if failing is not None:
                return self._refuse(refusal_text(failing), ev.CRITICAL)
            if mode == MISSION_MODE:
                refusal = self._mission.refusal(self._home, self._land.landed, self.config, self._inside_fence)
                if refusal is not None:
                    return self._refuse(f"Arming denied: {refusal}", ev.CRITICAL)
            if mode == OFFBOARD_MODE:
                refusal = self._offboard.unavailable_reason(self._t_us, self.config.com_of_loss_t,
                                                            self._core.state.flags)
                if refusal is not None:
                    return self._refuse(f"Arming denied: {refusal}", ev.CRITICAL)
            if mode in MANUAL_MODES:
                refusal = self._manual.arming_refusal(self.main_mode, self._core.state.flags, self._t_us)
                if refusal is not None:
                    return self._refuse(f"Arming denied: {refusal}", ev.CRITICAL)
        est = self._core.state
        if est.flags.position_ok and math.isfinite(est.lat_deg) and math.isfinite(est.alt_m):
            self._set_home_from(est, announce=False)   # PX4 sets home at arming
        self.armed = True
        self._status = None
        self._armed_at_us = self._t_us
        self._took_off = False
        self._landed_since_us = _LANDED_SINCE_NONE
        self._core.reset_control()
        self._emit(ev.INFO, "Armed" + (" (forced)" if force else ""), "arming")
        if (self.main_mode, self.sub_mode) == MISSION_MODE:
            self._start_mission_task(est)       # PX4: armed in Mission mode, the mission flies
        return Result(True, "armed")

    def request_disarm(self, force: bool = False) -> Result:
        if not self.armed:
            return Result(True, "already disarmed")
        if not force and not self._land.landed:
            return self._refuse("Disarming denied: not landed", ev.CRITICAL)
        self._disarm("forced" if force else "commanded")
        return Result(True, "disarmed")

    def request_mode(self, main_mode: int, sub_mode: int = 0) -> Result:
        main, sub = int(main_mode), int(sub_mode) if int(main_mode) == MAIN_AUTO else 0
        if self.terminated:
            return self._refuse(f"Mode {mode_name(main, sub)} denied: flight terminated", ev.CRITICAL)
        if (main, sub) == (self.main_mode, self.sub_mode):
            return Result(True, f"already in {self.mode_name}")
        name = mode_name(main, sub)
        if (main, sub) not in SUPPORTED_MODES:
            return self._refuse(f"Mode {name} not supported", ev.WARNING)
        if (main, sub) == (MAIN_AUTO, SUB_AUTO_TAKEOFF):
            return self.request_takeoff()
        if (main, sub) == (MAIN_AUTO, SUB_AUTO_RTL):
            return self.request_rtl()
        if (main, sub) == (MAIN_AUTO, SUB_AUTO_LAND):
            return self.request_land()
        if (main, sub) == MISSION_MODE:
            return self.request_mission()
        if (main, sub) == OFFBOARD_MODE:
            return self._request_offboard()
        if (main, sub) in MANUAL_MODES and main != MAIN_POSCTL:
            return self._request_manual(main)
        refusal = self._position_refusal(name)
        if refusal is not None:
            return refusal
        est = self._core.state
        if main == MAIN_POSCTL and self._manual.present(self._t_us):
            self._start_manual_task(main, est)
        else:
            self._nav.start_hold(est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad)
        self._set_mode(main, sub)
        return Result(True, f"mode {name}")

    def _request_manual(self, main: int) -> Result:
        """ALTCTL, STABILIZED, MANUAL, ACRO: armed, only while the mode can fly (manual_mode.py); the
        refusal is PX4's, a temporary one. Disarmed always (arming then checks)."""
        est = self._core.state
        if self.armed:
            reason = self._manual.unavailable_reason(main, est.flags, self._t_us)
            if reason is not None:
                text = f"{manual_mode.switch_refused_text(main)}: {reason}"
                self._emit(ev.CRITICAL, text, "refusal")
                return Result(False, text, temporary=True)
        self._start_manual_task(main, est)
        self._set_mode(main, 0)
        return Result(True, f"mode {mode_name(main, 0)}")

    def _start_manual_task(self, main: int, est) -> None:
        self._nav.start_manual(manual_mode.SPECS[main].kind, self._manual, est.yaw_rad)

    def _request_offboard(self) -> Result:
        """OFFBOARD: armed, only while the offboard setpoint stream is available (offboard_mode.py);
        the refusal is PX4's, a temporary one (COMMAND_ACK TEMPORARILY_REJECTED)."""
        est = self._core.state
        if self.armed:
            reason = self._offboard.unavailable_reason(self._t_us, self.config.com_of_loss_t, est.flags)
            if reason is not None:
                text = f"{SWITCH_REFUSED}: {reason}"
                self._emit(ev.CRITICAL, text, "refusal")
                return Result(False, text, temporary=True)
        self._enter_offboard(est)
        return Result(True, "offboard")

    def _enter_offboard(self, est, detail: str = "") -> None:
        """OFFBOARD, the navigator flying the offboard stream from now on (detail: the mode event's suffix)."""
        self._nav.start_offboard(self._offboard.signal, est.yaw_rad)
        self._set_mode(*OFFBOARD_MODE, detail)

    def request_hold(self) -> Result:
        return self.request_mode(MAIN_AUTO, SUB_AUTO_LOITER)

    def request_takeoff(self, alt_m: float = math.nan) -> Result:
        """AUTO.TAKEOFF to alt_m AMSL (MAV_CMD_NAV_TAKEOFF param7), at least MIS_TAKEOFF_ALT above
        home (NaN: that minimum), as PX4 (commander/takeoff_altitude.py)."""
        alt_m = float(alt_m)
        if math.isnan(alt_m):
            return self.request_takeoff_above_home(math.nan)
        if self._home is None:
            return self._refuse("Mode AUTO.TAKEOFF denied: no home position", ev.WARNING)
        return self.request_takeoff_above_home(alt_m - self._home.alt_m)

    def request_takeoff_above_home(self, height_m: float) -> Result:
        """AUTO.TAKEOFF to height_m above home (NaN or below MIS_TAKEOFF_ALT: MIS_TAKEOFF_ALT, with
        PX4's "Using minimum takeoff altitude"); holds there when done (PX4 COM_TAKEOFF_ACT 0)."""
        height_m = float(height_m)
        if math.isinf(height_m):
            return self._refuse(f"Takeoff denied: altitude {height_m:g} m is not finite", ev.WARNING)
        refusal = self._position_refusal("AUTO.TAKEOFF", need_home=True)
        if refusal is not None:
            return refusal
        est = self._core.state
        current_m = self._home.pos_ned_m[2] - est.pos_ned_m[2]
        target = takeoff_target(height_m, self.config.mis_takeoff_alt, current_m)
        for notice in target.notices:
            self._emit(notice.severity, notice.text, "info")
        target_m = target.height_m
        self._nav.start_takeoff(target_m)
        self._set_mode(MAIN_AUTO, SUB_AUTO_TAKEOFF, f" to {target_m:.1f} m above home")
        return Result(True, f"takeoff to {target_m:.1f} m above home")

    def request_land(self) -> Result:
        refusal = self._position_refusal("AUTO.LAND")
        if refusal is not None:
            return refusal
        est = self._core.state
        self._nav.start_land(est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad)
        self._set_mode(MAIN_AUTO, SUB_AUTO_LAND)
        return Result(True, "landing")

    def request_rtl(self) -> Result:
        refusal = self._position_refusal("AUTO.RTL", need_home=True)
        if refusal is not None:
            return refusal
        est = self._core.state
        dest = self._nav.start_rtl(est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad, self._home.pos_ned_m)
        self._set_mode(MAIN_AUTO, SUB_AUTO_RTL, "" if dest.rally_seq is None else f" to {dest.label}")
        return Result(True, f"returning to {dest.label}")

    def request_reposition(self, lat_deg: float, lon_deg: float, alt_m: float = math.nan,
                           speed_m_s: float = math.nan, yaw_rad: float = math.nan) -> Result:
        """Fly to lat/lon (deg) and alt_m AMSL (NaN: keep the altitude), facing yaw_rad (NaN: the
        point when far), at speed_m_s (> 0: the new cruise speed; else see Navigator.start_reposition),
        then hold there, in AUTO.LOITER (PX4 MAV_CMD_DO_REPOSITION). lat/lon NaN: keep the point
        held, change the altitude / yaw only; everything NaN: pause, i.e. hold where the vehicle
        stops (PX4's "All three set to NaN - pause vehicle", QGC's Pause)."""
        lat, lon, alt, yaw = float(lat_deg), float(lon_deg), float(alt_m), float(yaw_rad)
        refusal = self._position_refusal("AUTO.LOITER (reposition)")
        if refusal is not None:
            return refusal
        keep_point = math.isnan(lat) and math.isnan(lon)
        if keep_point and math.isnan(alt) and math.isnan(yaw):
            return self._pause()
        if not self.armed or self._land.landed:
            return self._refuse("Reposition denied: not flying (take off first)", ev.WARNING)
        est = self._core.state
        origin = est.origin
        if origin is None or math.isinf(alt) or math.isinf(yaw) or not (keep_point or (
                math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0 and abs(lon) <= 180.0)):
            return self._refuse(f"Reposition denied: location {lat_deg}, {lon_deg}, {alt_m} m is not valid",
                                ev.WARNING)
        try:
            if keep_point:
                target = (math.nan, math.nan, origin.to_local(origin.lat_deg, origin.lon_deg, alt)[2])
            else:
                target = origin.to_local(lat, lon, alt if math.isfinite(alt) else origin.alt_m)
        except ValueError as exc:
            return self._refuse(f"Reposition denied: {exc}", ev.WARNING)
        if not math.isfinite(alt):
            target = (target[0], target[1], math.nan)
        self._nav.start_reposition(est.pos_ned_m, est.vel_ned_m_s, yaw, target, float(speed_m_s))
        if (self.main_mode, self.sub_mode) != (MAIN_AUTO, SUB_AUTO_LOITER):
            self._set_mode(MAIN_AUTO, SUB_AUTO_LOITER)
        self._status = None
        speed = self._nav.cruise_speed_m_s
        if keep_point:
            text = f"Reposition to {alt:.1f} m AMSL here" if math.isfinite(alt) else "Reposition: new heading here"
        else:
            text = f"Reposition to {lat:.7f}, {lon:.7f} at {speed:.1f} m/s"
        self._emit(ev.INFO, text, "mode")
        return Result(True, "repositioning")

    def request_mission(self, first_seq: int | None = None) -> Result:
        """AUTO.MISSION (DO_SET_MODE, MAV_CMD_MISSION_START with first_seq): fly the stored mission
        from its current item, once it passes PX4's feasibility checks; disarmed, it starts at arming."""
        refusal = self._position_refusal("AUTO.MISSION", need_home=True)
        if refusal is not None:
            return refusal
        reason = self._mission.refusal(self._home, self._land.landed, self.config, self._inside_fence)
        if reason is None:
            reason = self._mission.prepare_start(first_seq)
        if reason is not None:
            return self._refuse(reason, ev.CRITICAL)
        if self.armed:
            self._start_mission_task(self._core.state)
        self._set_mode(MAIN_AUTO, SUB_AUTO_MISSION)
        return Result(True, "mission")

    def _pause(self) -> Result:
        """Hold where the vehicle stops, in AUTO.LOITER (on the ground: just the mode, as PX4)."""
        if not self.armed or self._land.landed:
            return self.request_hold()
        est = self._core.state
        self._nav.start_hold(est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad)
        if (self.main_mode, self.sub_mode) != (MAIN_AUTO, SUB_AUTO_LOITER):
            self._set_mode(MAIN_AUTO, SUB_AUTO_LOITER, " (paused)")
        else:
            self._status = None
            self._emit(ev.INFO, "Paused: holding position", "mode")
        return Result(True, "paused")

    def request_change_speed(self, speed_m_s: float) -> Result:
        """MAV_CMD_DO_CHANGE_SPEED: the auto tasks' horizontal speed (m/s, up to MPC_XY_VEL_MAX);
        NaN, -1 or 0: MPC_XY_CRUISE again. It applies at once to a reposition or Return in progress."""
        problem = cruise_speed_problem(speed_m_s, self.config.mpc_xy_vel_max)
        if problem is not None:
            return self._refuse(f"Change speed denied: {problem}", ev.WARNING)
        self._nav.set_cruise_speed(speed_m_s)
        speed = self._nav.cruise_speed_m_s
        default = is_default_request(speed_m_s)
        self._emit(ev.INFO, f"Speed {speed:.1f} m/s" + (" (MPC_XY_CRUISE)" if default else ""), "info")
        return Result(True, f"speed {speed:.1f} m/s")

    def request_orbit(self, radius_m: float, speed_m_s: float = math.nan, yaw_behaviour: float = math.nan,
                      lat_deg: float = math.nan, lon_deg: float = math.nan, alt_m: float = math.nan) -> Result:
        """MAV_CMD_DO_ORBIT: circle the centre lat/lon (deg; NaN: the orbit's, a new one's is the
        vehicle's position) at alt_m AMSL (NaN: likewise) with radius_m (sign: + clockwise),
        tangential speed_m_s and an ORBIT_YAW_BEHAVIOUR, in POSCTL.ORBIT (orbit_request.py has the
        defaults and limits). A new DO_ORBIT while orbiting changes what it gives."""
        refusal = self._position_refusal("POSCTL.ORBIT")
        if refusal is not None:
            return refusal
        if not self.armed or self._land.landed:
            return self._refuse("Orbit denied: not flying (take off first)", ev.WARNING)
        lat, lon, alt = float(lat_deg), float(lon_deg), float(alt_m)
        est = self._core.state
        origin = est.origin
        if origin is None or math.isinf(alt) or math.isnan(lat) != math.isnan(lon) or not (
                math.isnan(lat) or (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0
                                    and abs(lon) <= 180.0)):
            return self._refuse(f"Orbit denied: centre {lat_deg}, {lon_deg}, {alt_m} m is not valid", ev.WARNING)
        cfg = self.config
        resolved = resolve_orbit(self._nav.orbit_shape if self._in_orbit else None, radius_m, speed_m_s,
                                 yaw_behaviour, cfg.mc_orbit_rad_max, cfg.mc_orbit_yaw_mod)
        if resolved.shape is None:
            return self._refuse(resolved.refusal, ev.WARNING)
        try:
            centre = origin.to_local(lat if lat == lat else origin.lat_deg, lon if lon == lon else origin.lon_deg,
                                     alt if alt == alt else origin.alt_m)
        except ValueError as exc:
            return self._refuse(f"Orbit denied: {exc}", ev.WARNING)
        centre_ned = (centre[0] if lat == lat else math.nan, centre[1] if lat == lat else math.nan,
                      centre[2] if alt == alt else math.nan)
        for notice in resolved.notices:
            self._emit(notice.severity, notice.text, "info")
        was_orbiting = self._in_orbit
        self._nav.orbit(est.pos_ned_m, est.yaw_rad, centre_ned, resolved.shape)
        if was_orbiting:
            self._status = None
            self._emit(ev.INFO, f"Orbit: {describe_orbit(resolved.shape)}", "mode")
        else:
            self._set_mode(*ORBIT_MODE, f": {describe_orbit(resolved.shape)}")
        return Result(True, "orbiting")

    @property
    def _in_orbit(self) -> bool:
        return (self.main_mode, self.sub_mode) == ORBIT_MODE and self._nav.orbit_shape is not None

    @property
    def orbit_status(self) -> OrbitStatus | None:
        """The orbit flown (for ORBIT_EXECUTION_STATUS), None unless in POSCTL.ORBIT."""
        if not self._in_orbit:
            return None
        origin = self._core.state.origin
        centre = self._nav.orbit_centre_ned_m
        if origin is None or centre is None:
            return None
        lat, lon, alt = origin.to_geodetic(centre)
        shape = self._nav.orbit_shape
        return OrbitStatus(shape.signed_radius_m, float(lat), float(lon), float(alt), shape.yaw_behaviour)

    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> Result:
        """MAV_CMD_DO_SET_HOME with a given location (needs the estimator's local origin)."""
        origin = self._core.state.origin
        values = (lat_deg, lon_deg, alt_m)
        if origin is None or not all(math.isfinite(float(v)) for v in values):
            return self._refuse("Set home denied: no local origin or bad location", ev.WARNING)
        try:
            pos = origin.to_local(float(lat_deg), float(lon_deg), float(alt_m))
        except ValueError as exc:
            return self._refuse(f"Set home denied: {exc}", ev.WARNING)
        self._home = Home(float(lat_deg), float(lon_deg), float(alt_m), (float(pos[0]), float(pos[1]), float(pos[2])))
        self._status = None
        self._emit(ev.INFO, f"Home set to {lat_deg:.7f}, {lon_deg:.7f}, {alt_m:.1f} m", "info")
        return Result(True, "home set")

    # ------------------------------------------------------------------ internals
    def _start_mission_task(self, est) -> None:
        home_ned = self._home_ned()
        self._nav.start_mission(self._mission.items(), self._mission.progress, est.origin, est.pos_ned_m,
                                est.vel_ned_m_s, est.yaw_rad, home_ned, self._land.landed,
                                self._mission.new_upload)
        self._mission.note_started()

    def _home_ned(self):
        """Home in the estimator's frame (m); NaNs before home is set."""
        return self._home.pos_ned_m if self._home is not None else (math.nan,) * 3

    @property
    def _flying_mission(self) -> bool:
        """Armed in AUTO.MISSION with the navigator's mission task flying."""
        return (self.main_mode, self.sub_mode) == MISSION_MODE and self.armed and self._nav.in_mission

    def _inside_fence(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> bool:
        """Whether a mission item's point lies inside the geofence areas (mission feasibility)."""
        origin = self._core.state.origin
        if origin is None:
            return True
        north, east = (float(v) for v in origin.to_local(lat_deg, lon_deg, origin.alt_m)[:2])
        return self._geofence.fence.allows(north, east)

    def _run_mission_requests(self, est) -> None:
        """What the mission task asked of the commander this update (RTL, home, a stop)."""
        requests = self._nav.mission.requests
        self._nav.mission.requests = []
        for request in requests:
            kind = request[0]
            if kind == "rtl":
                self.request_rtl()
            elif kind == "set_home_here":
                self._set_home_from(est)
            elif kind == "set_home":
                self.set_home(*request[1:])
            elif kind == "hold":
                self._emit(ev.CRITICAL, request[1], "mode")
                self.request_hold()
            elif kind == "speed":
                self._nav.set_cruise_speed(request[1])

    def _on_plan_change(self, mission_type: int) -> None:
        """A new mission was stored (or cleared): flying one, the vehicle starts the new one at
        its current item (0), or holds when there is none."""
        if mission_type != MISSION_TYPE:
            return
        self._mission.note_new_upload()
        if not self._flying_mission:
            return
        est = self._core.state
        if self._mission.items():
            self._start_mission_task(est)
            self._emit(ev.INFO, "Mission changed: starting the new mission", "mode")
        else:
            self._emit(ev.WARNING, "Mission cleared: holding", "mode")
            self.request_hold()

    def _on_mission_jump(self, seq: int) -> None:
        """MISSION_SET_CURRENT: flying the mission, go to item seq now; else it starts there."""
        if not self._flying_mission:
            return
        est = self._core.state
        home_ned = self._home_ned()
        self._nav.jump_mission(seq, est.pos_ned_m, est.vel_ned_m_s, home_ned, self._land.landed)

    def _on_param_change(self, name: str, value: float) -> None:
        if name in _PARAM_NAMES or name in ("MPC_THR_HOVER", "MPC_THR_MIN"):
            self._config_dirty = True

    def _read_thrust_model(self) -> ThrustModel:
        params = self._core.params
        return ThrustModel(hover=float(params["MPC_THR_HOVER"]), minimum=float(params["MPC_THR_MIN"]),
                           hover_estimated=False)

    def _update_land_detector(self, t_us: int, est) -> None:
        was_landed = self._land.landed
        thrust = self._core.collective_thrust if self.armed else 0.0
        a = est.accel_ned_m_s2
        specific_force_ned = (a[0], a[1], a[2] - GRAVITY_M_S2)
        self._land.update(t_us, self.armed, est.vel_ned_m_s, est.omega_frd_rad_s, specific_force_ned,
                          thrust, self._thrust_model, self._nav.vz_setpoint_down_m_s, est.pos_ned_m[2])
        if not self.armed:
            return
        if was_landed and not self._land.landed:
            self._took_off = True
            self._landed_since_us = _LANDED_SINCE_NONE
            self._emit(ev.INFO, "Takeoff detected", "info")
        elif not was_landed and self._land.landed:
            self._landed_since_us = t_us
            self._emit(ev.INFO, "Landing detected", "info")

    def _update_home(self, est) -> None:
        if self._home is not None or self.armed:
            return
        if est.flags.position_ok and math.isfinite(est.lat_deg) and math.isfinite(est.alt_m):
            self._set_home_from(est)

    def _set_home_from(self, est, announce: bool = True) -> None:
        p = est.pos_ned_m
        self._home = Home(float(est.lat_deg), float(est.lon_deg), float(est.alt_m),
                          (float(p[0]), float(p[1]), float(p[2])))
        self._status = None
        text = f"Home set to {est.lat_deg:.7f}, {est.lon_deg:.7f}, {est.alt_m:.1f} m"
        if announce:
            self._emit(ev.INFO, text, "info")
        else:
            _log.debug("%s (at arming)", text)

    def _check_auto_disarm(self, t_us: int) -> None:
        if not self.armed or not self._land.landed:
            return
        cfg = self.config
        if self._took_off:
            if self._landed_since_us < 0:
                self._landed_since_us = t_us
            if cfg.com_disarm_land > 0 and t_us - self._landed_since_us >= cfg.com_disarm_land * 1e6:
                mode = (self.main_mode, self.sub_mode)
                self._disarm("auto: landed")
                if mode in MODES_LEFT_AFTER_LANDING:
                    self._enter_hold_after_landing()
        elif cfg.com_disarm_prflt > 0 and t_us - self._armed_at_us >= cfg.com_disarm_prflt * 1e6:
            self._disarm("auto: no takeoff")

    def _check_gcs_link(self, t_us: int, est) -> None:
        if not self._gcs_link.check_lost(t_us, self.config.com_dl_loss_t):
            return
        self._status = None
        action = self.config.nav_dll_act
        if action == DLL_ACT_DISABLED:
            self._emit(ev.WARNING, "GCS link lost (NAV_DLL_ACT 0: no action)", "failsafe")
            return
        self._failsafe = GCS_LINK_FAILSAFE
        if not self.armed or self._land.landed:
            self._emit(ev.WARNING, "GCS link lost (on the ground: no action)", "failsafe")
            return
        self._run_failsafe_action(action, GCS_LINK_FAILSAFE)

    def _check_offboard(self, t_us: int, est) -> None:
        """OFFBOARD's setpoint stream: COM_OBL_RC_ACT when it is lost, back to OFFBOARD when it returns
        while the fallback still flies (offboard_mode.py)."""
        mode = (self.main_mode, self.sub_mode)
        change = self._offboard.update(t_us, self.config.com_of_loss_t, est.flags, mode, self.armed)
        if change == LOST:
            cause = "offboard signal lost"
            response = offboard_loss.offboard_loss_response(self.config.com_obl_rc_act,
                                                            self._manual.present(t_us), self._home is not None,
                                                            self._land.landed)
            self._start_failsafe(OFFBOARD_FAILSAFE)
            self._announce_and_respond(response, cause)
            if self.armed and (self.main_mode, self.sub_mode) != OFFBOARD_MODE:
                self._offboard.fell_back_to((self.main_mode, self.sub_mode))
        elif change == REGAINED:
            self._end_failsafe((OFFBOARD_FAILSAFE,), True)
            self._enter_offboard(est, " (offboard signal regained)")
        self._end_failsafe((OFFBOARD_FAILSAFE,), self._offboard.fallback_mode is None)

    def _check_manual_control(self, t_us: int, est) -> None:
        """The manual control signal (manual_mode.py): NAV_RCL_ACT at a loss, the way back when it returns,
        the stick override to POSCTL; and POSCTL flies the sticks from the first sample in it."""
        mode = (self.main_mode, self.sub_mode)
        blocked = self._failsafe in BATTERY_FAILSAFES or self._failsafe == GEOFENCE_FAILSAFE
        change = self._manual.update(t_us, mode, self.armed, self._land.landed, blocked)
        if change == manual_mode.LOST:
            self._on_manual_control_lost(mode)
        elif change == manual_mode.REGAINED:
            self._status = None
            self._emit(ev.INFO, "Manual control regained", "failsafe")
            self._end_failsafe((MANUAL_CONTROL_FAILSAFE,), True)
            back = self._manual.return_mode((self.main_mode, self.sub_mode))
            if back is not None:
                self.request_mode(*back)
        elif change == manual_mode.OVERRIDE:
            self._emit(ev.INFO, manual_mode.TAKEOVER, "mode")
            self._end_failsafe((GCS_LINK_FAILSAFE, OFFBOARD_FAILSAFE, MANUAL_CONTROL_FAILSAFE), True)
            self.request_mode(MAIN_POSCTL, 0)
        if (self.main_mode, self.sub_mode) == (MAIN_POSCTL, 0) and self._nav.manual_kind is None \
                and self._manual.present(t_us):
            self._start_manual_task(MAIN_POSCTL, est)

    def _on_manual_control_lost(self, mode) -> None:
        """NAV_RCL_ACT in the air (PX4 failsafe.cpp fromNavDllOrRclActParam: the NAV_DLL_ACT values);
        0 reports only, except in a mode that needs the sticks, which holds (PX4's mode fallback)."""
        self._status = None
        action = self._manual.config.nav_rcl_act
        needs_sticks = mode in MANUAL_MODES and manual_mode.SPECS[mode[0]].needs_sticks
        if self._land.landed:
            self._emit(ev.WARNING, "Manual control lost (on the ground: no action)", "failsafe")
            return
        if action == DLL_ACT_DISABLED and not needs_sticks:
            self._emit(ev.WARNING, "Manual control lost (NAV_RCL_ACT 0: no action)", "failsafe")
            return
        response = failsafes.HOLD if action == DLL_ACT_DISABLED else failsafes.link_loss_response(
            action, self._home is not None)
        self._start_failsafe(MANUAL_CONTROL_FAILSAFE)
        self._announce_and_respond(response, "manual control lost")
        if response == failsafes.HOLD and (self.main_mode, self.sub_mode) != mode:
            self._manual.fell_back(mode, (self.main_mode, self.sub_mode))

    def _run_failsafe_action(self, action: int, cause: str) -> None:
        response = failsafes.link_loss_response(action, self._home is not None)
        if response == failsafes.HOLD and action != DLL_ACT_HOLD:
            self._emit(ev.WARNING, f"NAV_DLL_ACT {action} is not a PX4 action; holding", "failsafe")
        self._announce_and_respond(response, cause)

    def _announce_and_respond(self, response: str, cause: str) -> None:
        """'Failsafe: <cause>, <what it does>' (CRITICAL), then the response carried out."""
        self._emit(ev.CRITICAL, f"Failsafe: {cause}, {RESPONSE_ANNOUNCEMENTS[response]}", "failsafe")
        self._respond(response, cause)

    def _start_failsafe(self, name: str) -> None:
        """VehicleStatus.failsafe is name from now (HEARTBEAT CRITICAL while armed)."""
        self._failsafe = name
        self._status = None

    def _end_failsafe(self, names, cause_ended: bool) -> None:
        """The failsafe (VehicleStatus.failsafe one of names) is over once its cause ended."""
        if cause_ended and self._failsafe in names:
            self._failsafe = None
            self._status = None

    def _respond(self, response: str, cause: str, hold_ned_m=None) -> None:
        """Carry out a failsafe response (failsafes.py); a HOLD at hold_ned_m when given."""
        if response == failsafes.DISARM:
            self._disarm(f"failsafe: {cause}")
            return
        if response == failsafes.RETURN:
            result = self.request_rtl()
        elif response == failsafes.LAND:
            result = self.request_land()
        elif response in offboard_loss.MANUAL_FALLBACK_MODES:
            result = self.request_mode(offboard_loss.MANUAL_FALLBACK_MODES[response], 0)
            if not result.ok:                 # PX4's chain goes on to Hold (offboard_loss.py)
                result = self.request_hold()
        elif hold_ned_m is not None:
            self._nav.hold_at(hold_ned_m, self._core.state.yaw_rad)
            self._set_mode(MAIN_AUTO, SUB_AUTO_LOITER, f" ({cause})")
            result = Result(True, "holding")
        else:
            result = self.request_hold()
        if not result.ok:  # e.g. no position estimate: the last resort is to descend in place
            self._emit(ev.CRITICAL, f"Failsafe action refused ({result.reason})", "failsafe")
            if self.armed and not self._land.landed:
                self._emit(ev.CRITICAL, position_loss.DESCEND_TEXT, "failsafe")
                self._start_descend()

    def _check_geofence(self, est) -> None:
        response = self._geofence.update(est, self._home, self.armed, not self._land.landed,
                                         (self.main_mode, self.sub_mode))
        self._end_failsafe((GEOFENCE_FAILSAFE,), not self._geofence.breached)
        if response is not None:
            self._carry_out_geofence(response)

    def _carry_out_geofence(self, response: GeofenceResponse) -> None:
        self._emit(ev.CRITICAL, response.text, "failsafe")
        if response.action == WARN:
            return
        self._start_failsafe(GEOFENCE_FAILSAFE)
        self._respond(response.action, "geofence", response.hold_ned_m)

    def _check_battery(self) -> None:
        """The battery failsafe (battery_failsafe.py) at this step's level; its action carried out."""
        response = self._battery_failsafe.update(self.armed, not self._land.landed, (self.main_mode, self.sub_mode),
                                                 self._home is not None, self.config.com_low_bat_act)
        self._end_failsafe(BATTERY_FAILSAFES, not self._battery_failsafe.acting)
        if response is None:
            return
        self._status = None
        self._emit(response.severity, response.text, "failsafe")
        if response.action is not None:
            self._start_failsafe(response.failsafe)
            self._respond(response.action, "battery")

    def _refresh_rally_points(self, est) -> None:
        items = self._rally_plan.items_if_due(est.origin)
        if items is None:
            return
        try:
            self._nav.set_rally_points(rally_points(items, est.origin))
        except RallyError as error:
            self._nav.set_rally_points(NO_RALLY_POINTS)
            self._emit(ev.CRITICAL, f"Rally points refused: {error}", "refusal")

    def _finish_takeoff(self, est) -> None:
        """Takeoff reached its altitude: hold there (PX4 COM_TAKEOFF_ACT 0, Hold)."""
        self._nav.hold_at(self._nav.target_ned_m, est.yaw_rad)
        self._set_mode(MAIN_AUTO, SUB_AUTO_LOITER, " (takeoff complete)")

    def _enter_hold_after_landing(self) -> None:
        est = self._core.state
        self._nav.start_hold(est.pos_ned_m, est.vel_ned_m_s, est.yaw_rad)
        self._set_mode(MAIN_AUTO, SUB_AUTO_LOITER, " (landed)")

    def _position_refusal(self, name: str, need_home: bool = False) -> Result | None:
        if self.terminated:
            return self._refuse(f"Mode {name} denied: flight terminated", ev.CRITICAL)
        est = self._core.state
        if not est.flags.position_ok or not math.isfinite(est.pos_ned_m[0]):
            return self._refuse(f"Mode {name} denied: no valid position estimate", ev.WARNING)
        if need_home and self._home is None:
            return self._refuse(f"Mode {name} denied: no home position", ev.WARNING)
        return None

    def _set_mode(self, main: int, sub: int, detail: str = "") -> None:
        changed = (main, sub) != (self.main_mode, self.sub_mode)
        if changed and (self.main_mode, self.sub_mode) == MISSION_MODE:
            self._mission.pause()
        self.main_mode, self.sub_mode = main, sub
        self._status = None
        self._emit(ev.INFO, f"Mode {mode_name(main, sub)}{detail}" if changed
                   else f"Mode {mode_name(main, sub)} restarted{detail}", "mode")

    def _disarm(self, why: str) -> None:
        self.armed = False
        self._position_loss.end()
        self._end_failsafe((MOTOR_FAILSAFE,), True)     # its action is over; the motor stays marked failed
        self._status = None
        self._landed_since_us = _LANDED_SINCE_NONE
        self._emit(ev.INFO, f"Disarmed ({why})", "arming")

    def _refresh_checks(self) -> None:
        est = self._core.state
        # a fix noted after the last step (the commander steps at 50 Hz) counts as age 0
        age_us = max(0, self._t_us - self._gps_fix_t_us) if self._gps_fix_t_us >= 0 else -1
        limits = AttitudeLimits(float(self.config.fd_fail_r), float(self.config.fd_fail_p))
        self._checks = preflight_checks(est.flags, self._gps_fix_type, age_us, self._home is not None,
                                        est.roll_rad, est.pitch_rad, limits, self._core.needs_gps) \
            + (self._geofence.arming_check(est, self._home),
               self._battery_failsafe.arming_check(self.config.com_arm_bat_min))
        self._checks_t_us = self._t_us

    def _refuse(self, text: str, severity: int) -> Result:
        self._emit(severity, text, "refusal")
        return Result(False, text)

    def _emit(self, severity: int, text: str, kind: str) -> None:
        _log.info("%s", text)
        self._events.emit(severity, text, kind)


_PARAM_NAMES = frozenset(d.name for d in PARAMS) | frozenset(BORROWED_PARAM_NAMES)
