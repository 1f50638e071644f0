"""The app's state as MAVLink messages: the one place that reads the app for telemetry.

What is read (the contract, see docs/architecture.md "What the MAVLink interface reads"):
  app.airframe.mav_type
  app.core.state (EstimateView, the estimate read in place): q_ned_frd, roll_rad, pitch_rad, yaw_rad, omega_frd_rad_s,
      pos_ned_m, vel_ned_m_s, lat_deg, lon_deg, alt_m (AMSL), flags.attitude_ok,
      flags.position_xy_ok, flags.position_z_ok, flags.position_ok
  app.core.collective_thrust (0..1)
  app.gps: the last HIL_GPS fix or None, with time_us, fix_type, lat_deg, lon_deg, alt_m,
      vel_ned_m_s, eph_m, epv_m, satellites
  app.commander.status (VehicleStatus): armed, main_mode, sub_mode, landed_state, checks, home, failsafe,
      battery_warning, manual_signal
  app.commander.orbit_status (OrbitStatus or None): radius_m, lat_deg, lon_deg, alt_m
  app.battery (Battery): connected, voltage_v, cell_voltage_v, cell_count, current_a, remaining,
      consumed_mah, energy_consumed_j, time_remaining_s, charge_state
  app.commander.setpoint (Setpoint): pos_ned_m, yawspeed_rad_s, flies_attitude
  app.core.outputs (ControlOutputs): mode, vel_sp_ned_m_s, accel_sp_ned_m_s2, yaw_sp_rad, q_sp_ned_frd,
      rate_sp_frd_rad_s, collective_thrust
  app.core.state.origin (LocalOrigin or None): the setpoint's lat/lon (POSITION_TARGET_GLOBAL_INT)
  app.actuator_controls: the 16 HIL_ACTUATOR_CONTROLS values last sent
  app.airframe.channels: index and kind ("motor" | "servo") of each used control
  app.mission_progress (MissionProgress): current_seq, total, state; app.plans (PlanStore):
      get(mission_type).opaque_id of the mission, fence and rally plans
"""
from __future__ import annotations

import math
import time
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink import messages as m
from autopilot.mavlink import mission_messages as mm
from autopilot.mavlink import setpoint_messages as sm
from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_MISSION, base_mode_flags, encode_custom_mode
from autopilot.commander.status import MANUAL_SIGNAL_MISSING, MANUAL_SIGNAL_PRESENT

S = mavlink
SENSORS = (S.MAV_SYS_STATUS_SENSOR_3D_GYRO | S.MAV_SYS_STATUS_SENSOR_3D_ACCEL | S.MAV_SYS_STATUS_SENSOR_3D_MAG
           | S.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | S.MAV_SYS_STATUS_SENSOR_GPS | S.MAV_SYS_STATUS_AHRS
           | S.MAV_SYS_STATUS_SENSOR_BATTERY)
CONTROLS = (S.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | S.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
            | S.MAV_SYS_STATUS_SENSOR_YAW_POSITION | S.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
            | S.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
RC_RECEIVER = S.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
PREARM = S.MAV_SYS_STATUS_PREARM_CHECK

# Commander check name (autopilot/commander/checks.py) -> the SYS_STATUS health bit its
# failure clears; the other checks (position estimate, estimator, home) only clear PREARM_CHECK.
CHECK_SENSOR_BITS = {
    "gyro": S.MAV_SYS_STATUS_SENSOR_3D_GYRO,
    "accel": S.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
    "mag": S.MAV_SYS_STATUS_SENSOR_3D_MAG,
    "baro": S.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
    "GPS fix": S.MAV_SYS_STATUS_SENSOR_GPS,
    "GPS quality": S.MAV_SYS_STATUS_SENSOR_GPS,
    "attitude estimate": S.MAV_SYS_STATUS_AHRS,
    "battery": S.MAV_SYS_STATUS_SENSOR_BATTERY,
}
GPS_FIX_3D = 3   # GPS_FIX_TYPE_3D_FIX


def system_status(status) -> int:
    """HEARTBEAT.system_status (MAV_STATE) of a VehicleStatus: STANDBY disarmed, ACTIVE armed, CRITICAL
    armed with a failsafe active (PX4 mavlink/streams/HEARTBEAT.hpp), and EMERGENCY while that failsafe
    stands on an emergency battery level (PX4 keeps CRITICAL there: this stack tells the two apart);
    FLIGHT_TERMINATION after a flight termination (PX4 HEARTBEAT.hpp: vehicle_status.nav_state TERMINATION)."""
    if status.terminated:
        return S.MAV_STATE_FLIGHT_TERMINATION
    if not status.armed:
        return S.MAV_STATE_STANDBY
    if status.failsafe is None:
        return S.MAV_STATE_ACTIVE
    if status.battery_warning == S.MAV_BATTERY_CHARGE_STATE_EMERGENCY:
        return S.MAV_STATE_EMERGENCY
    return S.MAV_STATE_CRITICAL


def _global_valid(est) -> bool:
    return est.flags.position_ok and est.lat_deg == est.lat_deg and est.alt_m == est.alt_m



def manual_signal_bits(manual_signal: str) -> tuple[int, int, int]:
    """MAV_SYS_STATUS_SENSOR_RC_RECEIVER in SYS_STATUS (present, enabled, health) as PX4 sets it
    (streams/SYS_STATUS.hpp fillOutComponent on health_component remote_control, set by
    commander/HealthAndArmingChecks/rcAndDataLinkCheck.cpp): a present signal is present and healthy;
    a missing one is an arming-check failure ("No manual control input") for the modes that need
    it, so not healthy, and enabled ("enabled if present or unhealthy (required, but missing)");
    with stick input disabled (COM_RC_IN_MODE 4) nothing needs it: no bit."""
    if manual_signal == MANUAL_SIGNAL_PRESENT:
        return RC_RECEIVER, RC_RECEIVER, RC_RECEIVER
    if manual_signal == MANUAL_SIGNAL_MISSING:
        return 0, RC_RECEIVER, 0
    return 0, 0, 0

class VehicleMessages:
    """Builds each telemetry message from the app's current state (None: nothing to send)."""

    def __init__(self, app, encoder, rx_counters=None, unix_time_us: Callable[[], int] | None = None) -> None:
        self._app = app
        self._rx = rx_counters
        self._enc = encoder
        self._unix_time_us = unix_time_us or (lambda: time.time_ns() // 1000)
        self.mav_type = m.MAV_TYPES[app.airframe.mav_type]
        self._cpu_mark = (time.process_time(), time.monotonic())
        self._builders: dict[int, Callable[[int], object]] = {
            S.MAVLINK_MSG_ID_HEARTBEAT: self.heartbeat,
            S.MAVLINK_MSG_ID_SYS_STATUS: self.sys_status,
            S.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: self.extended_sys_state,
            S.MAVLINK_MSG_ID_ATTITUDE: self.attitude,
            S.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: self.attitude_quaternion,
            S.MAVLINK_MSG_ID_LOCAL_POSITION_NED: self.local_position_ned,
            S.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self.global_position_int,
            S.MAVLINK_MSG_ID_GPS_RAW_INT: self.gps_raw_int,
            S.MAVLINK_MSG_ID_HOME_POSITION: self.home_position,
            S.MAVLINK_MSG_ID_VFR_HUD: self.vfr_hud,
            S.MAVLINK_MSG_ID_SYSTEM_TIME: self.system_time,
            S.MAVLINK_MSG_ID_BATTERY_STATUS: self.battery_status,
            S.MAVLINK_MSG_ID_ALTITUDE: self.altitude,
            S.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: self.position_target_local_ned,
            S.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: self.position_target_global_int,
            S.MAVLINK_MSG_ID_ATTITUDE_TARGET: self.attitude_target,
            S.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: self.servo_output_raw,
            S.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: self.orbit_execution_status,
            S.MAVLINK_MSG_ID_MISSION_CURRENT: self.mission_current,
        }
        self._channel_kinds = {ch.index: ch.kind for ch in app.airframe.channels}

    def can_build(self, msg_id: int) -> bool:
        return msg_id in self._builders

    def build(self, msg_id: int, t_us: int):
        return self._builders[msg_id](t_us)

    # ----- messages ----------------------------------------------------------------------
    def heartbeat(self, t_us: int):
        st = self._app.commander.status
        base = base_mode_flags(st.main_mode, st.sub_mode, st.armed)
        return m.heartbeat(self._enc, self.mav_type, base, encode_custom_mode(st.main_mode, st.sub_mode),
                           system_status(st))

    def sensor_bits(self) -> tuple[int, int, int]:
        """SYS_STATUS (present, enabled, health); the RC receiver bit from the manual control signal
        (manual_signal_bits)."""
        app = self._app
        st = app.commander.status
        est = app.core.state
        sensors = SENSORS if app.battery.connected else SENSORS & ~S.MAV_SYS_STATUS_SENSOR_BATTERY
        present = sensors | CONTROLS | PREARM
        enabled = sensors | PREARM | (CONTROLS if st.armed else 0)
        health = present
        all_ok = True
        for check in st.checks:
            if not check.ok:
                all_ok = False
                health &= ~CHECK_SENSOR_BITS.get(check.name, 0)
        gps = app.gps
        if gps is None or gps.fix_type < GPS_FIX_3D:
            health &= ~S.MAV_SYS_STATUS_SENSOR_GPS
        if not est.flags.attitude_ok:
            health &= ~S.MAV_SYS_STATUS_AHRS
        if st.motor_failure_mask:    # PX4 failureDetectorCheck: health component motors_escs
            health &= ~S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        if not all_ok:
            health &= ~PREARM
        rc_present, rc_enabled, rc_health = manual_signal_bits(st.manual_signal)
        return present | rc_present, enabled | rc_enabled, health | rc_health

    def sys_status(self, t_us: int):
        present, enabled, health = self.sensor_bits()
        bat = self._app.battery
        if bat.connected:
            voltage_v, current_a, remaining = bat.voltage_v, bat.current_a, bat.remaining
        else:
            voltage_v = current_a = remaining = math.nan     # no battery: MAVLink's unknowns
        return m.sys_status(self._enc, present, enabled, health, self._cpu_load_permille(), voltage_v,
                            current_a, remaining, self._errors_comm())

    def extended_sys_state(self, t_us: int):
        return m.extended_sys_state(self._enc, self._app.commander.status.landed_state)

    def attitude(self, t_us: int):
        est = self._app.core.state
        return m.attitude(self._enc, t_us, est.roll_rad, est.pitch_rad, est.yaw_rad, est.omega_frd_rad_s)

    def attitude_quaternion(self, t_us: int):
        est = self._app.core.state
        return m.attitude_quaternion(self._enc, t_us, est.q_ned_frd, est.omega_frd_rad_s)

    def local_position_ned(self, t_us: int):
        est = self._app.core.state
        if not (est.flags.position_xy_ok or est.flags.position_z_ok):
            return None
        return m.local_position_ned(self._enc, t_us, est.pos_ned_m, est.vel_ned_m_s)

    def global_position_int(self, t_us: int):
        est = self._app.core.state
        if not _global_valid(est):
            return None
        home = self._app.commander.status.home
        above_home_m = est.alt_m - home.alt_m if home is not None else -est.pos_ned_m[2]
        return m.global_position_int(self._enc, t_us, est.lat_deg, est.lon_deg, est.alt_m, above_home_m,
                                     est.vel_ned_m_s, est.yaw_rad)

    def gps_raw_int(self, t_us: int):
        gps = self._app.gps
        if gps is None:
            return m.gps_raw_int(self._enc, t_us, S.GPS_FIX_TYPE_NO_GPS, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0),
                                 math.nan, math.nan, 0)
        return m.gps_raw_int(self._enc, gps.time_us, gps.fix_type, gps.lat_deg, gps.lon_deg, gps.alt_m,
                             gps.vel_ned_m_s, gps.eph_m, gps.epv_m, gps.satellites)

    def home_position(self, t_us: int):
        home = self._app.commander.status.home
        if home is None:
            return None
        return m.home_position(self._enc, t_us, home.lat_deg, home.lon_deg, home.alt_m, home.pos_ned_m)

    def vfr_hud(self, t_us: int):
        est = self._app.core.state
        alt_m = est.alt_m if _global_valid(est) else -est.pos_ned_m[2]
        return m.vfr_hud(self._enc, est.vel_ned_m_s, est.yaw_rad, self._throttle(), alt_m)

    def system_time(self, t_us: int):
        return m.system_time(self._enc, self._unix_time_us(), t_us)

    def battery_status(self, t_us: int):
        """Only with a battery simulated (SIM_BAT_ENABLE 1): PX4 streams one per battery it has."""
        b = self._app.battery
        if not b.connected:
            return None
        return m.battery_status(self._enc, b.cell_voltage_v, b.cell_count, b.current_a, b.consumed_mah,
                                b.energy_consumed_j, b.remaining, b.time_remaining_s, b.charge_state)

    def altitude(self, t_us: int):
        est = self._app.core.state
        home = self._app.commander.status.home
        amsl = est.alt_m if _global_valid(est) else math.nan
        above_home = -(est.pos_ned_m[2] - home.pos_ned_m[2]) if home is not None else math.nan
        return m.altitude(self._enc, t_us, amsl, -est.pos_ned_m[2], above_home)

    def position_target_local_ned(self, t_us: int):
        """The commanded position (NaN on an axis under velocity control) with the velocity and
        acceleration setpoints the position and velocity loops made of it, the yaw setpoint and
        the yaw-rate feed-forward; only while the position controller runs (PX4 sends it when
        mc_pos_control publishes: not when idle, not with an attitude or rate setpoint)."""
        out = self._position_controller_outputs()
        if out is None:
            return None
        sp = self._app.commander.setpoint
        return sm.position_target_local_ned(self._enc, t_us, sp.pos_ned_m, out.vel_sp_ned_m_s, out.yaw_sp_rad,
                                            out.accel_sp_ned_m_s2, sp.yawspeed_rad_s)

    def position_target_global_int(self, t_us: int):
        """The horizontal position setpoint as lat/lon with its altitude AMSL (the estimate's when
        the altitude is not position-controlled) and the controller's velocity, acceleration and
        yaw: while the position controller holds a horizontal position, with a global position
        (PX4: while position control is enabled and its current setpoint has a lat/lon)."""
        out = self._position_controller_outputs()
        est = self._app.core.state
        sp = self._app.commander.setpoint
        if out is None or est.origin is None or math.isnan(sp.pos_ned_m[0]):
            return None
        down_m = sp.pos_ned_m[2] if not math.isnan(sp.pos_ned_m[2]) else est.pos_ned_m[2]
        lat, lon, alt = est.origin.to_geodetic((sp.pos_ned_m[0], sp.pos_ned_m[1], down_m))
        return sm.position_target_global_int(self._enc, t_us, lat, lon, alt, out.vel_sp_ned_m_s,
                                             out.accel_sp_ned_m_s2, out.yaw_sp_rad, sp.yawspeed_rad_s)

    def _position_controller_outputs(self):
        """The control outputs while the position controller runs (flying a position, velocity or
        acceleration setpoint), else None."""
        out = self._app.core.outputs
        if out.mode != "flying" or self._app.commander.setpoint.flies_attitude:
            return None
        return out

    def attitude_target(self, t_us: int):
        out = self._app.core.outputs
        if out.mode != "flying":
            return None
        return sm.attitude_target(self._enc, t_us, out.q_sp_ned_frd, out.rate_sp_frd_rad_s, out.collective_thrust)

    def servo_output_raw(self, t_us: int):
        return sm.servo_output_raw(self._enc, t_us, self._app.actuator_controls, self._channel_kinds)

    def orbit_execution_status(self, t_us: int):
        """Only while orbiting (PX4 streams it when its orbit_status topic updates)."""
        orbit = self._app.commander.orbit_status
        if orbit is None:
            return None
        return m.orbit_execution_status(self._enc, t_us, orbit.radius_m, orbit.lat_deg, orbit.lon_deg, orbit.alt_m)

    def mission_current(self, t_us: int):
        """The mission's progress with the opaque ids of the three plans; mission_mode 1 in
        AUTO.MISSION, else 2 (suspended)."""
        app = self._app
        progress, plans = app.mission_progress, app.plans
        st = app.commander.status
        in_mission = st.main_mode == MAIN_AUTO and st.sub_mode == SUB_AUTO_MISSION
        return mm.mission_current(
            self._enc, progress.current_seq, progress.total, progress.state,
            mm.MISSION_MODE_MISSION if in_mission else mm.MISSION_MODE_SUSPENDED,
            plans.get(S.MAV_MISSION_TYPE_MISSION).opaque_id, plans.get(S.MAV_MISSION_TYPE_FENCE).opaque_id,
            plans.get(S.MAV_MISSION_TYPE_RALLY).opaque_id)

    # ----- helpers -----------------------------------------------------------------------
    def _throttle(self) -> float:
        """Collective thrust demand, 0..1 (VFR_HUD.throttle, as PX4 reports it); 0 disarmed."""
        if not self._app.commander.status.armed:
            return 0.0
        return self._app.core.collective_thrust

    def _errors_comm(self) -> int:
        """Broken frames received on all links (SYS_STATUS.errors_comm)."""
        rx = self._rx
        return 0 if rx is None else rx.bad_frames + rx.truncated_frames

    def _cpu_load_permille(self) -> int:
        """This process's CPU time over wall time since the previous SYS_STATUS, in 0.1 %."""
        cpu_now, wall_now = time.process_time(), time.monotonic()
        cpu_then, wall_then = self._cpu_mark
        self._cpu_mark = (cpu_now, wall_now)
        wall = wall_now - wall_then
        return 0 if wall <= 0.0 else int(min(1000.0, 1000.0 * (cpu_now - cpu_then) / wall))
