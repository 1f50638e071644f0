"""The `autopilot` process's loop: one iteration per HIL_SENSOR, in lockstep as PX4.

receive HIL_SENSOR -> core.on_sensor -> commander.update -> core.control -> send exactly one
HIL_ACTUATOR_CONTROLS -> battery -> iface.poll -> Zenoh. HIL_GPS feeds core.on_gps. The
autopilot has no clock of its own: its time is the HIL_SENSOR time_usec, so every timeout is in
simulation time (the three clocks: clock.py). Only two things run on wall time: the HEARTBEAT
that starts the sensor stream (1 Hz until sensors flow, and again while the link is silent) and
the HIL link loss detection (no HIL_SENSOR for hil_timeout_s wall); while the link is silent
(before the first HIL_SENSOR and during an outage) the GCS endpoints are polled on wall time so
ground stations still see heartbeats. The components are built by wiring.py, after the kernel
warm-up (warmup.py).
"""
from __future__ import annotations

import logging
import math
import time
from typing import Callable

import numpy as np

from autopilot import wiring
from autopilot.airframe import load_autopilot_airframe
from autopilot.clock import Clocks
from autopilot.commander.px4_modes import encode_custom_mode
from autopilot.commander.state_machine import Commander
from autopilot.events import EventBus
from autopilot.faults.injection import FailureInjection
from autopilot.faults.sensor_path import SensorFaults
from autopilot.flight_core import FlightCore
from autopilot.hil.core_steering import SendTimer
from autopilot.hil.link import ID_HIL_GPS, ID_HIL_SENSOR, ID_HIL_STATE_QUATERNION, HilLink
from autopilot.hil.messages import gps_fix_from_hil_gps, ground_truth_from_hil_state
from autopilot.loop_stats import LoopStats
from autopilot.mavlink.interface import MavlinkInterface
from autopilot.navigator.navigator import Navigator
from autopilot.warmup import warm_up_flight_core
from autopilot.wiring import AppConfig
from contract.hil_timing import SENSOR_PERIOD_US
from contract.ports import system_id

log = logging.getLogger("autopilot")

HEARTBEAT_PERIOD_S = 1.0          # wall, while no sensors flow (PX4 sends one; we repeat until answered)
SILENT_POLL_PERIOD_S = 0.02       # wall, GCS endpoint polling while the HIL link is silent
RECEIVE_WAIT_S = 0.05             # longest block in one receive (keeps wall-time duties on time)
GROUND_TRUTH_INTERVAL_US = SENSOR_PERIOD_US   # HIL_STATE_QUATERNION once per HIL_SENSOR (PX4 asks 5000 us)


class AutopilotApp:
    """What the MAVLink interface reads: .core, .commander, .params, .events, .airframe,
    .battery, .gps, .plans, .mission_progress, .faults, .time_us()."""

    def __init__(self, config: AppConfig, wall_clock: Callable[[], float] = time.monotonic,
                 should_stop: Callable[[], bool] = lambda: False) -> None:
        self.config = config
        self._wall = wall_clock
        self.instance = config.instance
        self.system_id = system_id(config.instance)
        self.airframe = load_autopilot_airframe(config.airframe)
        self.events = EventBus()
        self.params = wiring.open_params(config, self.airframe)
        warm_s = warm_up_flight_core(self.airframe, self.params.as_dict(), should_stop)
        log.info("flight core kernels ready in %.2f s", warm_s)
        self.core = FlightCore(self.airframe, self.params.as_dict(), ground_truth=config.use_ground_truth)
        self.navigator = Navigator()
        self.telemetry = wiring.make_telemetry(config)
        if self.telemetry is not None:
            wiring.publish_events(self.events, self.telemetry, self.time_us)
        self.plans = wiring.open_plans(config, self.events)     # mission, geofence, rally points (a bad file:
        self.mission_progress = wiring.make_mission_progress(self.plans)   # an ERROR event, on Zenoh too)
        self.battery = wiring.make_battery(self.airframe, self.params)
        self.commander = Commander(self.core, self.params, self.navigator, self.events, plans=self.plans,
                                   mission_progress=self.mission_progress, battery=self.battery)
        wiring.route_param_changes(self.params, self.core, self.battery)
        self._motor_channels = wiring.motor_channels(self.airframe)
        self.faults = FailureInjection(len(self._motor_channels))   # MAV_CMD_INJECT_FAILURE (SYS_FAILURE_EN)
        self._sensor_faults = SensorFaults(self.faults)
        wiring.route_fault_changes(self.faults, self.battery, self.commander)
        self.gps = None
        start_unix_s = time.time()
        self.iface = MavlinkInterface(self, config.endpoints, system_id=self.system_id,
                                      extra_endpoints=wiring.zenoh_mavlink_links(config, self.telemetry),
                                      tlogs=wiring.tlog_opener(config, start_unix_s),
                                      tlog_epoch_us=int(start_unix_s * 1e6))
        self.hil = HilLink(config.hil, clock=wall_clock, busy_poll_s=config.hil_busy_poll_s)
        self.packer = wiring.make_packer(self.system_id, self.airframe)
        self.stats = LoopStats()
        self.send_timer = SendTimer()     # keeps the process off the simulator's core (hil/core_steering.py)
        # arrays handed to the core each iteration (no per-iteration allocation)
        self._controls = np.zeros(16)
        self._last_reply = None           # the last HIL_ACTUATOR_CONTROLS (a view, valid until the next)
        self.clock = Clocks(silent_since_wall=wall_clock())   # silent (wall schedule) until sensors flow
        # link state (wall time)
        self._last_sensor_wall = -math.inf
        self._next_heartbeat_wall = -math.inf
        self._next_silent_poll_wall = -math.inf
        self._next_stats_wall = -math.inf
        self._ground_truth_seen = False
        self._hil_was_down = False
        self.sensor_messages = 0
        self.iterations = 0
        self.repeats = 0
        self.hil_losses = 0

    # ------------------------------------------------------------------ the MAVLink side reads these
    def time_us(self) -> int:
        """The vehicle's time: flight time (clock.py), microseconds."""
        return self.clock.t_us

    def schedule_us(self, now_wall: float | None = None) -> int:
        """Schedule time of the MAVLink streams (clock.py), microseconds."""
        if now_wall is None and self.clock.silent:
            now_wall = self._wall()
        return self.clock.schedule_us(now_wall)

    @property
    def actuator_controls(self):
        """The 16 HIL_ACTUATOR_CONTROLS values of the last iteration (motors 0..1, servos -1..1)."""
        return self._controls

    @property
    def sensors_flowing(self) -> bool:
        return not self.clock.silent

    @property
    def link_lost(self) -> bool:
        """Sensors flowed, then stopped for longer than hil_timeout_s (wall)."""
        return not self.sensors_flowing and self.hil_losses > 0

    @property
    def time_jumps(self) -> int:
        """How often the simulation time went backwards or leapt (a new simulator)."""
        return self.clock.time_jumps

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
        timeout = RECEIVE_WAIT_S if not self.sensors_flowing else min(RECEIVE_WAIT_S, self.config.hil_timeout_s)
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
        if self.sensors_flowing and now - self._last_sensor_wall > self.config.hil_timeout_s:
            self._on_link_lost(now)
        if not self.sensors_flowing:
            if now >= self._next_heartbeat_wall:
                self._next_heartbeat_wall = now + HEARTBEAT_PERIOD_S
                self._send_heartbeat()
            if now >= self._next_silent_poll_wall:
                self._next_silent_poll_wall = now + SILENT_POLL_PERIOD_S
                self.iface.poll(self.clock.t_us, self.schedule_us(now))
        if self.config.stats_period_s > 0 and now >= self._next_stats_wall:
            if self._next_stats_wall > -math.inf:
                log.info("loop: %s", self.stats.summary(self.clock.t_us))
            self._next_stats_wall = now + self.config.stats_period_s

    def _send_heartbeat(self) -> None:
        cmd = self.commander
        self.hil.send(self.packer.heartbeat(cmd.armed, encode_custom_mode(cmd.main_mode, cmd.sub_mode)))
        if self.config.use_ground_truth:       # with every heartbeat: a restarted simulator is asked again
            self.hil.send(self.packer.set_message_interval(ID_HIL_STATE_QUATERNION, GROUND_TRUTH_INTERVAL_US))

    def _on_link_lost(self, now: float) -> None:
        self.clock.go_silent(self._last_sensor_wall)
        self._next_heartbeat_wall = now
        self._next_silent_poll_wall = now
        self.hil_losses += 1
        cmd = self.commander
        log.warning("HIL link lost: no HIL_SENSOR for %.1f s wall at sim t=%.3f s (%s, %s); motors get "
                    "no commands; GCS links served on wall time", now - self._last_sensor_wall,
                    self.clock.t_us / 1e6, "armed" if cmd.armed else "disarmed",
                    "landed" if cmd.landed else "in the air")

    def _on_link_back(self, now: float, sim_t: int) -> None:
        outage_s = self.clock.silent_for_s(now)
        cmd = self.commander
        log.warning("HIL link back after %.1f s wall: HIL_SENSOR at sim t=%.3f s; %s", outage_s, sim_t / 1e6,
                    "continuing the flight" if cmd.armed and not cmd.landed else "continuing")

    # ------------------------------------------------------------------ HIL messages
    def _on_hil_sensor(self, frame) -> None:
        """One HIL_SENSOR (hil.frames.SensorFrame, reused by the link: read it here, keep nothing)."""
        self.sensor_messages += 1
        if frame.sensor_id != 0:     # lockstep runs on IMU 0, the primary (PX4 SimulatorMavlink)
            return
        now = self._wall()
        self._last_sensor_wall = now
        if not self.sensors_flowing:
            if self.hil_losses:
                self._on_link_back(now, frame.time_usec)
            else:
                log.info("sensors flowing from the simulator at %s (sim t=%.3f s)", self.config.hil,
                         frame.time_usec / 1e6)
            self.clock.end_silence(now)
        sim_t = frame.time_usec
        if sim_t == self.clock.sim_t_last and self._last_reply is not None:
            self.repeats += 1        # the simulator re-sends while paused: answer again, do not step
            self.hil.send(self._last_reply)
            return
        stats = self.stats
        t0 = time.perf_counter()
        t_us = self.clock.advance(sim_t)
        core, cmd = self.core, self.commander
        if self.faults.any_active:
            self._on_faulted_sensor(t_us, frame)
        else:
            core.on_sensor(t_us, frame.accel_frd, frame.gyro_frd, frame.mag_frd, frame.abs_pressure_hpa,
                           frame.temperature_c, frame.fields_updated)
        t1 = time.perf_counter()
        cmd.update(t_us)
        t2 = time.perf_counter()
        armed = cmd.outputs_enabled      # armed and not terminated
        core.control(t_us, cmd.setpoint, armed, self._controls)
        if self.faults.any_active:
            for motor in self.faults.stopped_motors():    # an injected motor failure: its output stops
                self._controls[self._motor_channels[motor]] = 0.0
        t3 = time.perf_counter()
        reply = self.packer.actuator_controls(sim_t, self._controls, armed)
        self._last_reply = reply
        self.hil.send(reply)
        t4 = time.perf_counter()
        self.battery.maybe_update(t_us, self._controls, armed, core.state.alt_m)
        self.iface.poll(t_us, self.clock.schedule_of(t_us))
        if self.telemetry is not None:
            self.telemetry.maybe_publish(t_us, cmd, core, self._controls, self.battery)
        t5 = time.perf_counter()
        self.iterations += 1
        stats.add(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)
        self.send_timer.note(t4 - t3)
        stats.mark(t_us)

    def _on_faulted_sensor(self, t_us: int, frame) -> None:
        """core.on_sensor with the injected sensor failures applied (faults/sensor_path.py)."""
        f = self._sensor_faults
        f.sample(frame.accel_frd, frame.gyro_frd, frame.mag_frd, frame.abs_pressure_hpa, frame.fields_updated)
        self.core.on_sensor(t_us, f.accel_frd_m_s2, f.gyro_frd_rad_s, f.mag_frd_gauss, float(f.abs_pressure_hpa[0]),
                            frame.temperature_c, f.fields_updated)

    def _on_hil_gps(self, msg) -> None:
        if self.iterations == 0:
            return                   # no time yet: the first HIL_SENSOR sets the clock
        t_us = self.clock.t_us
        fix = gps_fix_from_hil_gps(msg, t_us)
        if self.faults.any_active:
            fix = self._sensor_faults.fix(fix)
        self.gps = fix               # None while an injected GPS failure drops it (GPS_RAW_INT: no GPS)
        if fix is None:
            return
        self.commander.note_gps_fix(t_us, fix.fix_type)
        self.core.on_gps(t_us, fix.lat_deg, fix.lon_deg, fix.alt_m, fix.vel_ned_m_s,
                         fix.eph_m, fix.epv_m, fix.fix_type, max(0, fix.satellites))

    def _on_hil_state(self, msg) -> None:
        if not self.config.use_ground_truth:
            return                   # the simulator streams it by default; unused without the flag
        if not self._ground_truth_seen:
            self._ground_truth_seen = True
            log.info("flying on ground truth: first HIL_STATE_QUATERNION at sim t=%.3f s", msg.time_usec / 1e6)
        truth = ground_truth_from_hil_state(msg)
        self.core.on_ground_truth(self.clock.t_us, truth)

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
                f"fast_frames={self.hil.fast_frames} sim_t={self.clock.t_us / 1e6:.3f} s "
                f"hil_counters={self.hil.counters.as_dict()}{self._zenoh_summary()} "
                f"loop: {self.stats.summary(self.clock.t_us)}")

    def _zenoh_summary(self) -> str:
        """Puts per published key and what came in on mavlink/{i}/in, for the exit line."""
        tm = self.telemetry
        if tm is None:
            return ""
        return (f" zenoh_puts={tm.seq} mavlink_in_received={tm.mavlink_in_received} "
                f"mavlink_in_dropped={tm.mavlink_in_dropped}")
