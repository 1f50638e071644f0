"""The `autopilot` process: HIL link, flight core, commander, MAVLink interface, telemetry.

One iteration per HIL_SENSOR (lockstep, as PX4): receive HIL_SENSOR -> core.on_sensor ->
commander.update -> core.control -> send exactly one HIL_ACTUATOR_CONTROLS -> battery ->
iface.poll -> Zenoh. HIL_GPS feeds core.on_gps. The autopilot has no clock of its own: its time
is the HIL_SENSOR time_usec, so every timeout is in simulation time. Only two things run on
wall time: the HEARTBEAT that starts the sensor stream (1 Hz until sensors flow, and again while
the link is silent) and the HIL link loss detection (no HIL_SENSOR for hil_timeout_s wall); while
the link is silent (before the first HIL_SENSOR and during an outage) the GCS endpoints are polled
on wall time so ground stations still see heartbeats.

Clocks:
- sim time: HIL_SENSOR.time_usec, echoed in each HIL_ACTUATOR_CONTROLS.
- flight time (t_us, time_us()): sim time plus an offset that changes only when the simulator's
  time goes backwards or leaps (a restarted simulator), so the core, the commander and every
  MAVLink timestamp (time_boot_ms) see a monotonic clock that advances exactly as the simulation
  does: with one simulator, time_boot_ms == sim time / 1000. It is 0 before the first HIL_SENSOR
  and stands still while the simulation does.
- schedule time: flight time plus the wall duration of the silent periods (the wait for the
  simulator at start, HIL outages). The MAVLink streams are scheduled in it, so they continue
  through a silent period (their timestamps standing still) and never run backwards.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from autopilot.airframe import load_autopilot_airframe
from contract.physical_constants import STANDARD_GRAVITY_M_S2
from contract.ports import system_id
from autopilot.battery import Battery, motor_max_power_w
from autopilot.commander import Commander
from autopilot.core_steering import SendTimer
from autopilot.events import EventBus
from autopilot.flight_core import FLIGHT_CORE_PARAMS, FlightCore
from autopilot.hil_link import (
    ID_HIL_GPS, ID_HIL_SENSOR, ID_HIL_STATE_QUATERNION, HilAddress, HilLink,
)
from autopilot.hil_messages import HilPacker, gps_fix_from_hil_gps, ground_truth_from_hil_state
from autopilot.mavlink.endpoints import EndpointConfig
from autopilot.mavlink.interface import MavlinkInterface
from autopilot.mavlink.params import ParamStore, all_param_defs
from autopilot.mavlink.tlog import TlogWriter, tlog_path
from autopilot.mavlink.zenoh_endpoint import ZenohMavlinkEndpoint
from autopilot.mavlink.px4_modes import encode_custom_mode
from autopilot.navigator import Navigator
from autopilot.loop_stats import LoopStats
from autopilot.telemetry import AutopilotTelemetry

log = logging.getLogger("autopilot")

HEARTBEAT_PERIOD_S = 1.0          # wall, while no sensors flow (PX4 sends one; we repeat until answered)
SILENT_POLL_PERIOD_S = 0.02       # wall, GCS endpoint polling while the HIL link is silent
RECEIVE_WAIT_S = 0.05             # longest block in one receive (keeps wall-time duties on time)
MAX_SIM_STEP_US = 1_000_000       # a larger forward leap of sim time counts as a new simulation
GROUND_TRUTH_INTERVAL_US = 4000   # HIL_STATE_QUATERNION once per HIL_SENSOR (PX4 asks 5000 us)
BATTERY_PERIOD_US = 20_000        # battery model steps at 50 Hz of sim time (the charge integrates the
                                  # current held over the step; PX4's battery_status runs at ~100 Hz)
WARM_UP_STEPS = 3500              # scratch iterations before the link opens: 14 s of sim time, past
                                  # EKF2_REQ_GPS_H (10 s) so the GPS fusion kernels run too
MAV_TYPES = {"QUADROTOR": mavlink.MAV_TYPE_QUADROTOR, "HEXAROTOR": mavlink.MAV_TYPE_HEXAROTOR,
             "TRICOPTER": mavlink.MAV_TYPE_TRICOPTER}
# SYS_AUTOSTART reported per frame type (PX4 airframe numbers: 4001 generic quadcopter,
# 6001 generic hexarotor x)
SYS_AUTOSTART_BY_TYPE = {"QUADROTOR": 4001, "HEXAROTOR": 6001}


@dataclass(frozen=True)
class AppConfig:
    airframe: str
    instance: int
    hil: HilAddress
    endpoints: tuple[EndpointConfig, ...]
    state_dir: Path | None = None
    use_ground_truth: bool = False
    zenoh: bool = True
    zenoh_connect: str | None = None
    zenoh_mavlink: bool = True        # with zenoh: a MAVLink link on mavlink/{i}/out and /in
    tlog_dir: Path | None = None      # a .tlog per MAVLink link per run in this directory (None: none)
    hil_timeout_s: float = 1.0
    stats_period_s: float = 0.0       # > 0: log loop statistics this often (wall)


def app_param_defs():
    """Every parameter of the autopilot (the sources listed in autopilot/mavlink/params.py)."""
    return all_param_defs()


class StartupCancelled(Exception):
    """A stop was requested (SIGINT / SIGTERM) while the app was still starting."""


def warm_up_flight_core(airframe, params: dict, should_stop: Callable[[], bool] = lambda: False) -> float:
    """Run a scratch FlightCore through its paths at rest (IMU, mag, baro, GPS fusion, control
    idle / hold / disarmed) so numba compiles or loads every kernel before the HIL link opens:
    otherwise the first lockstep steps stall on the compiler and the simulator pauses.
    Returns the wall seconds it took; StartupCancelled once should_stop() is true (checked
    between iterations, so a stop during a cold compile waits for that kernel only)."""
    from autopilot.setpoint import Setpoint

    start = time.perf_counter()
    core = FlightCore(airframe, params)
    accel = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])  # at rest, level (FRD, m/s^2)
    gyro = np.zeros(3)
    mag = np.array([0.21, 0.0, 0.42])            # a mid-latitude field, FRD gauss
    out = np.zeros(16)
    hold = Setpoint.hold((0.0, 0.0, -1.0), 0.0)
    idle = Setpoint.on_ground_idle()
    for k in range(1, WARM_UP_STEPS + 1):
        if should_stop():
            raise StartupCancelled(f"stop requested during the warm-up ({time.perf_counter() - start:.1f} s in)")
        t_us = k * 4000
        core.on_sensor(t_us, accel, gyro, mag, 955.0, 20.0, 0x1FFF)
        if k % 25 == 0:
            core.on_gps(t_us, 47.397742, 8.545594, 488.0, (0.0, 0.0, 0.0), 0.5, 0.8, 3, 12)
        core.control(t_us, hold if k % 3 == 0 else idle, k % 2 == 0, out)
        if k % 50 == 0:
            core.estimate, core.outputs   # noqa: B018  (snapshot kernels)
    return time.perf_counter() - start


class AutopilotApp:
    """What the MAVLink interface reads: .core, .commander, .params, .events, .airframe,
    .battery, .gps, .time_us()."""

    def __init__(self, config: AppConfig, wall_clock: Callable[[], float] = time.monotonic,
                 should_stop: Callable[[], bool] = lambda: False) -> None:
        if config.use_ground_truth and not hasattr(FlightCore, "on_ground_truth"):
            raise RuntimeError("--use-ground-truth: this FlightCore has no ground-truth input "
                               "(FlightCore.on_ground_truth)")
        self.config = config
        self._wall = wall_clock
        self.instance = config.instance
        self.system_id = system_id(config.instance)
        self.airframe = load_autopilot_airframe(config.airframe)
        self.events = EventBus()
        self.params = self._open_params(config)
        warm_s = warm_up_flight_core(self.airframe, self.params.as_dict(), should_stop)
        log.info("flight core kernels ready in %.2f s", warm_s)
        self.core = FlightCore(self.airframe, self.params.as_dict(), ground_truth=config.use_ground_truth)
        self._core_param_names = frozenset(d.name for d in FLIGHT_CORE_PARAMS)
        self.navigator = Navigator()
        self.commander = Commander(self.core, self.params, self.navigator, self.events)
        self.battery = self._make_battery()
        self.params.subscribe(self._on_param_change)
        self.gps = None
        self.telemetry = AutopilotTelemetry(config.instance, config.zenoh_connect) if config.zenoh else None
        zenoh_links = ()
        if self.telemetry is not None:
            self.events.subscribe(self._publish_event)
            if config.zenoh_mavlink:
                zenoh_links = (ZenohMavlinkEndpoint(self.telemetry),)
        start_unix_s = time.time()
        self.iface = MavlinkInterface(self, config.endpoints, system_id=self.system_id,
                                      extra_endpoints=zenoh_links, tlogs=self._tlog_opener(start_unix_s),
                                      tlog_epoch_us=int(start_unix_s * 1e6))
        self.hil = HilLink(config.hil, clock=wall_clock)
        self.packer = HilPacker(self.system_id, mavlink.MAV_COMP_ID_AUTOPILOT1,
                                MAV_TYPES.get(self.airframe.mav_type, mavlink.MAV_TYPE_GENERIC))
        self.stats = LoopStats()
        self.send_timer = SendTimer()     # keeps the process off the simulator's core (core_steering.py)
        # arrays handed to the core each iteration (no per-iteration allocation)
        self._controls = np.zeros(16)
        self._next_battery_us = 0
        self._battery_t_us = 0
        self._last_reply = None           # the last HIL_ACTUATOR_CONTROLS (a view, valid until the next)
        # clocks
        self._t_us = 0                    # flight time of the last iteration
        self._sim_t_last: int | None = None
        self._sim_offset_us = 0
        self._nominal_step_us = 4000
        self._schedule_offset_us = 0      # accumulated wall duration of silent periods (start, outages)
        # link state (wall time)
        self._sensors_flowing = False
        self._last_sensor_wall = -math.inf
        self._silent_since_wall = wall_clock()    # the schedule clock runs on wall time until sensors flow
        self._next_heartbeat_wall = -math.inf
        self._next_silent_poll_wall = -math.inf
        self._next_stats_wall = -math.inf
        self._ground_truth_seen = False
        self._hil_was_down = False
        self.sensor_messages = 0
        self.iterations = 0
        self.repeats = 0
        self.hil_losses = 0
        self.time_jumps = 0

    # ------------------------------------------------------------------ the MAVLink side reads these
    def time_us(self) -> int:
        """The vehicle's time: flight time (see the module docstring), microseconds."""
        return self._t_us

    def schedule_us(self, now_wall: float | None = None) -> int:
        """Schedule time of the MAVLink streams (see the module docstring), microseconds."""
        if not self._sensors_flowing:
            now = self._wall() if now_wall is None else now_wall
            return self._t_us + self._schedule_offset_us + int((now - self._silent_since_wall) * 1e6)
        return self._t_us + self._schedule_offset_us

    @property
    def actuator_controls(self):
        """The 16 HIL_ACTUATOR_CONTROLS values of the last iteration (motors 0..1, servos -1..1)."""
        return self._controls

    @property
    def link_lost(self) -> bool:
        """Sensors flowed, then stopped for longer than hil_timeout_s (wall)."""
        return not self._sensors_flowing and self.hil_losses > 0

    # ------------------------------------------------------------------ setup
    def _open_params(self, config: AppConfig) -> ParamStore:
        defs = app_param_defs()
        names = {d.name for d in defs}
        overrides = {}
        for name, value in self.airframe.param_overrides.items():
            if name in names:
                overrides[name] = value
            else:
                log.warning("airframe %s: parameter %s is not in the table; ignored", self.airframe.name, name)
        autostart = SYS_AUTOSTART_BY_TYPE.get(self.airframe.mav_type)
        if autostart is not None and "SYS_AUTOSTART" in names:
            overrides.setdefault("SYS_AUTOSTART", autostart)
        path = None
        if config.state_dir is not None:
            path = Path(config.state_dir) / f"params_instance{config.instance}.json"
        store = ParamStore(defs, path, overrides)
        for problem in store.load_problems:
            log.warning("%s", problem)
        return store

    def _make_battery(self) -> Battery:
        channels, powers = [], []
        for ch in self.airframe.channels:
            if ch.kind == "motor":
                rotor = self.airframe.rotors[ch.target]
                channels.append(ch.index)
                powers.append(motor_max_power_w(rotor.km_nm_s2, rotor.w_max_rad_s))
        return Battery(self.params, channels, powers)

    def _tlog_opener(self, start_unix_s: float):
        """link name -> a new TlogWriter in config.tlog_dir (tlog.py names it); None without a dir."""
        directory = self.config.tlog_dir
        if directory is None:
            return None

        def open_tlog(link_name: str) -> TlogWriter:
            writer = TlogWriter.open(tlog_path(directory, self.instance, link_name, start_unix_s))
            log.info("MAVLink %s link logged to %s", link_name, writer.path)
            return writer
        return open_tlog

    def _publish_event(self, event) -> None:
        self.telemetry.publish_event(self._t_us, event)

    def _on_param_change(self, name: str, value: float) -> None:
        if name in self._core_param_names:
            try:
                self.core.apply_params({name: value})
            except ValueError as exc:
                log.error("parameter %s=%s not applied to the flight core: %s", name, value, exc)
        if name.startswith(("BAT", "SIM_BAT")):
            self.battery.apply_params(self.params)

    # ------------------------------------------------------------------ the loop
    def run(self, should_stop: Callable[[], bool]) -> None:
        """Serve the HIL link and the GCS endpoints until should_stop() is true."""
        if self.telemetry is not None:
            self.telemetry.start()
        log.info("autopilot %d (%s, system id %d) toward the simulator at %s", self.instance,
                 self.airframe.name, self.system_id, self.config.hil)
        try:
            while not should_stop():
                self.step_once()
        finally:
            self.close()

    def step_once(self) -> None:
        """One pass: wall-time duties, then up to RECEIVE_WAIT_S waiting for the simulator."""
        now = self._wall()
        if not self.hil.maintain():                     # TCP not (yet) connected
            self._hil_was_down = True
            self._wall_duties(now)
            time.sleep(min(RECEIVE_WAIT_S, SILENT_POLL_PERIOD_S))
            return
        if self._hil_was_down:                          # just connected: speak first at once
            self._hil_was_down = False
            self._next_heartbeat_wall = now
        self._wall_duties(now)
        timeout = RECEIVE_WAIT_S if not self._sensors_flowing else min(RECEIVE_WAIT_S, self.config.hil_timeout_s)
        self.hil.receive(timeout, self._on_hil_message)

    def _on_hil_message(self, msg_id: int, msg) -> None:
        if msg_id == ID_HIL_SENSOR:
            self._on_hil_sensor(msg)
        elif msg_id == ID_HIL_GPS:
            self._on_hil_gps(msg)
        elif msg_id == ID_HIL_STATE_QUATERNION:
            self._on_hil_state(msg)
        else:
            self.hil.counters.unhandled_message += 1

    def _wall_duties(self, now: float) -> None:
        if self._sensors_flowing and now - self._last_sensor_wall > self.config.hil_timeout_s:
            self._on_link_lost(now)
        if not self._sensors_flowing:
            if now >= self._next_heartbeat_wall:
                self._next_heartbeat_wall = now + HEARTBEAT_PERIOD_S
                self._send_heartbeat()
            if now >= self._next_silent_poll_wall:
                self._next_silent_poll_wall = now + SILENT_POLL_PERIOD_S
                self.iface.poll(self._t_us, self.schedule_us(now))
        if self.config.stats_period_s > 0 and now >= self._next_stats_wall:
            if self._next_stats_wall > -math.inf:
                log.info("loop: %s", self.stats.summary(self._t_us))
            self._next_stats_wall = now + self.config.stats_period_s

    def _send_heartbeat(self) -> None:
        cmd = self.commander
        self.hil.send(self.packer.heartbeat(cmd.armed, encode_custom_mode(cmd.main_mode, cmd.sub_mode)))
        if self.config.use_ground_truth:       # with every heartbeat: a restarted simulator is asked again
            self.hil.send(self.packer.set_message_interval(ID_HIL_STATE_QUATERNION, GROUND_TRUTH_INTERVAL_US))

    def _on_link_lost(self, now: float) -> None:
        self._sensors_flowing = False
        self._silent_since_wall = self._last_sensor_wall
        self._next_heartbeat_wall = now
        self._next_silent_poll_wall = now
        self.hil_losses += 1
        cmd = self.commander
        log.warning("HIL link lost: no HIL_SENSOR for %.1f s wall at sim t=%.3f s (%s, %s); motors get "
                    "no commands; GCS links served on wall time", now - self._last_sensor_wall,
                    self._t_us / 1e6, "armed" if cmd.armed else "disarmed",
                    "landed" if cmd.landed else "in the air")

    def _on_link_back(self, now: float, sim_t: int) -> None:
        outage_s = now - self._silent_since_wall
        cmd = self.commander
        log.warning("HIL link back after %.1f s wall: HIL_SENSOR at sim t=%.3f s; %s", outage_s, sim_t / 1e6,
                    "continuing the flight" if cmd.armed and not cmd.landed else "continuing")

    # ------------------------------------------------------------------ HIL messages
    def _flight_time(self, sim_t: int) -> int:
        """Flight time for a new HIL_SENSOR time (see the module docstring)."""
        last = self._sim_t_last
        if last is not None:
            step = sim_t - last
            if 0 < step <= MAX_SIM_STEP_US:
                self._nominal_step_us = step
            else:
                self.time_jumps += 1
                self._sim_offset_us = self._t_us + self._nominal_step_us - sim_t
                log.warning("simulation time jumped from %.6f s to %.6f s (a new simulator?); the "
                            "autopilot's clock continues at %.6f s", last / 1e6, sim_t / 1e6,
                            (sim_t + self._sim_offset_us) / 1e6)
        self._sim_t_last = sim_t
        return sim_t + self._sim_offset_us

    def _on_hil_sensor(self, frame) -> None:
        """One HIL_SENSOR (hil_frames.SensorFrame, reused by the link: read it here, keep nothing)."""
        self.sensor_messages += 1
        if frame.sensor_id != 0:     # lockstep runs on IMU 0, the primary (PX4 SimulatorMavlink)
            return
        now = self._wall()
        self._last_sensor_wall = now
        if not self._sensors_flowing:
            if self.hil_losses:
                self._on_link_back(now, frame.time_usec)
            else:
                log.info("sensors flowing from the simulator at %s (sim t=%.3f s)", self.config.hil,
                         frame.time_usec / 1e6)
            # the schedule clock ran on wall time while silent; keep it continuous from here
            self._schedule_offset_us += int((now - self._silent_since_wall) * 1e6)
            self._sensors_flowing = True
        sim_t = frame.time_usec
        if sim_t == self._sim_t_last and self._last_reply is not None:
            self.repeats += 1        # the simulator re-sends while paused: answer again, do not step
            self.hil.send(self._last_reply)
            return
        stats = self.stats
        t0 = time.perf_counter()
        t_us = self._flight_time(sim_t)
        self._t_us = t_us
        core, cmd = self.core, self.commander
        core.on_sensor(t_us, frame.accel_frd, frame.gyro_frd, frame.mag_frd, frame.abs_pressure_hpa,
                       frame.temperature_c, frame.fields_updated)
        t1 = time.perf_counter()
        cmd.update(t_us)
        t2 = time.perf_counter()
        armed = cmd.armed
        core.control(t_us, cmd.setpoint, armed, self._controls)
        t3 = time.perf_counter()
        reply = self.packer.actuator_controls(sim_t, self._controls, armed)
        self._last_reply = reply
        self.hil.send(reply)
        t4 = time.perf_counter()
        if t_us >= self._next_battery_us or t_us < self._battery_t_us:
            self._battery_t_us = t_us
            self._next_battery_us = t_us + BATTERY_PERIOD_US
            self.battery.update(t_us, self._controls, armed)
        self.iface.poll(t_us, t_us + self._schedule_offset_us)
        if self.telemetry is not None:
            self.telemetry.maybe_publish(t_us, cmd, core, self._controls, self.battery)
        t5 = time.perf_counter()
        self.iterations += 1
        stats.add(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)
        self.send_timer.note(t4 - t3)
        stats.mark(t_us)

    def _on_hil_gps(self, msg) -> None:
        if self.iterations == 0:
            return                   # no time yet: the first HIL_SENSOR sets the clock
        fix = gps_fix_from_hil_gps(msg, self._t_us)
        self.gps = fix
        self.commander.note_gps_fix(self._t_us, fix.fix_type)
        self.core.on_gps(self._t_us, fix.lat_deg, fix.lon_deg, fix.alt_m, fix.vel_ned_m_s,
                         fix.eph_m, fix.epv_m, fix.fix_type, max(0, fix.satellites))

    def _on_hil_state(self, msg) -> None:
        if not self.config.use_ground_truth:
            return                   # the simulator streams it by default; unused without the flag
        if not self._ground_truth_seen:
            self._ground_truth_seen = True
            log.info("flying on ground truth: first HIL_STATE_QUATERNION at sim t=%.3f s", msg.time_usec / 1e6)
        truth = ground_truth_from_hil_state(msg)
        self.core.on_ground_truth(self._t_us, truth)

    # ------------------------------------------------------------------ shutdown
    def close(self) -> None:
        if self.telemetry is not None:
            self.telemetry.close()
        self.iface.close()
        self.hil.close()
        problem = self.params.save_if_dirty()
        if problem:
            log.error("parameters not saved: %s", problem)

    def summary(self) -> str:
        return (f"iterations={self.iterations} sensor_messages={self.sensor_messages} repeats={self.repeats} "
                f"hil_losses={self.hil_losses} time_jumps={self.time_jumps} cpu_moves={self.send_timer.moves} "
                f"fast_frames={self.hil.fast_frames} sim_t={self._t_us / 1e6:.3f} s "
                f"hil_counters={self.hil.counters.as_dict()}{self._zenoh_summary()} "
                f"loop: {self.stats.summary(self._t_us)}")

    def _zenoh_summary(self) -> str:
        """Puts per published key and what came in on mavlink/{i}/in, for the exit line."""
        tm = self.telemetry
        if tm is None:
            return ""
        return (f" zenoh_puts={tm.seq} mavlink_in_received={tm.mavlink_in_received} "
                f"mavlink_in_dropped={tm.mavlink_in_dropped}")
