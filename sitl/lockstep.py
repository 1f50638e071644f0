"""The simulation loop: sensors -> send -> wait for the actuator reply -> physics -> pace.

One iteration is one sensor period (4000 us of sim time, 250 Hz) at sim time `t_us`:

1. drain the link (late or extra messages), apply the newest actuator message if any;
2. reset the vehicle if asked (Zenoh `sitl/{i}/reset`); move the faults to `t_us`
   (sitl/faults/: scheduled ones and those asked for on `sitl/{i}/fault`); sample the sensors for `t_us` and send
   HIL_SENSOR (bit 31 of fields_updated on the first one after a reset), HIL_GPS when the GPS has a fix due, and
   HIL_STATE_QUATERNION at the interval the autopilot asked for (default 50 Hz);
3. publish ground truth over Zenoh at 50 Hz of sim time;
4. get the actuator input for this step (see the phases below);
5. integrate the physics `physics_hz / 250` substeps to `t_us + 4000`;
6. pace against the wall clock (`speed` x real time; 0 = as fast as the link allows).

Phases:
- waiting for the peer: nothing is sent and time does not advance until a HEARTBEAT arrives;
- freewheel: steps run in real time (x speed) with zero actuator input until the first
  HIL_ACTUATOR_CONTROLS arrives; one carrying HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP switches
  to lockstep (unless --no-lockstep), one without it to free running;
- lockstep: each step waits for the reply to its HIL_SENSOR. A reply that does not come within
  PAUSE_AFTER_S wall pauses the simulation (one log line); the pending HIL_SENSOR is re-sent
  every RESEND_PERIOD_S so a restarted autopilot picks it up; the reply resumes it (one line);
- free running (--no-lockstep): real time (x speed), using the latest actuator values.

The sequence of physics inputs depends only on the actuator messages received for each step
and the fault schedule (in sim time), so the same seed, the same replies and the same schedule
give bit-identical ground truth.
"""

from __future__ import annotations

import enum
import logging
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from contract.step_costs import sitl_step_costs_line
from sitl.environment import isa
from sitl.geo import ned_to_geodetic
from contract.rate_limited_log import RateLimitedLog
from sitl.hil_link import HilLink
from contract.hil_timing import SENSOR_PERIOD_US, SENSOR_RATE_HZ
from sitl.hil_messages import HilPacker

log = logging.getLogger("sitl.lockstep")

START_TIME_US = SENSOR_PERIOD_US   # first HIL_SENSOR stamp: PX4 treats a timestamp of 0 as "never"
PAUSE_AFTER_S = 1.0                # wall seconds without a lockstep reply before the sim pauses
RESEND_PERIOD_S = 0.5              # wall seconds between re-sends of the pending HIL_SENSOR
STOP_CHECK_S = 0.05                # longest a blocking wait runs before checking for a stop request
MAX_PACE_LAG_S = 0.2               # behind schedule by more than this: re-anchor instead of racing
DEFAULT_STATE_INTERVAL_US = 20_000     # HIL_STATE_QUATERNION default, 50 Hz
TELEMETRY_INTERVAL_US = 20_000         # ground truth over Zenoh, 50 Hz of sim time
STATUS_INTERVAL_US = 1_000_000         # link status over Zenoh, 1 Hz of sim time
_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED            # 128: HIL_ACTUATOR_CONTROLS.mode bit
_LOCKSTEP_FLAG = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP   # 1: HIL_ACTUATOR_CONTROLS.flags bit
_SENSOR_PERIOD_S = SENSOR_PERIOD_US * 1e-6
_ISA_SEA_LEVEL_DENSITY = isa(0.0).density_kg_m3   # kg/m^3, 1.225 (ISA 1976)
_STATE_MSG_ID = mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION
_FIXED_RATE_MSG_IDS = (mavlink.MAVLINK_MSG_ID_HIL_SENSOR, mavlink.MAVLINK_MSG_ID_HIL_GPS)


class Phase(enum.Enum):
    WAITING_FOR_PEER = "waiting for the autopilot's HEARTBEAT"
    FREEWHEEL = "freewheeling until the first actuator message"
    LOCKSTEP = "lockstep"
    FREE_RUNNING = "free running (no lockstep)"


def substeps_per_sensor_step(physics_hz: int) -> int:
    """Physics substeps per 4000 us sensor step; ValueError unless physics_hz is a multiple of 250."""
    if isinstance(physics_hz, bool) or not isinstance(physics_hz, int) or physics_hz <= 0:
        raise ValueError(f"physics rate must be a positive integer in Hz, got {physics_hz!r}")
    if physics_hz % SENSOR_RATE_HZ or 1_000_000 % physics_hz:
        raise ValueError(f"physics rate {physics_hz} Hz must be a multiple of the {SENSOR_RATE_HZ} Hz "
                         f"sensor rate that divides 1 s into whole microseconds (250, 500, 1000, 2000 ...)")
    return physics_hz // SENSOR_RATE_HZ


@dataclass(frozen=True)
class LoopConfig:
    speed: float = 1.0          # 1 = real time, k = k x real time, 0 = as fast as possible
    lockstep: bool = True       # False: --no-lockstep, run free with the latest actuator values
    physics_hz: int = 1000      # physics substep rate; a multiple of 250

    def __post_init__(self):
        if not (math.isfinite(self.speed) and self.speed >= 0.0):
            raise ValueError(f"speed must be 0 (unthrottled) or a positive factor, got {self.speed}")
        substeps_per_sensor_step(self.physics_hz)


class StepTimes:
    """Accumulated wall seconds per phase of the step, for the summary and the benchmark."""

    __slots__ = ("sensors", "send", "telemetry", "wait", "physics", "pace")

    def __init__(self):
        for name in self.__slots__:
            setattr(self, name, 0.0)

    def per_step_us(self, steps: int) -> dict[str, float]:
        n = max(steps, 1)
        return {name: getattr(self, name) / n * 1e6 for name in self.__slots__}

    def step_costs_line(self, steps: int, instance: int) -> str:
        """The JSON line logged at exit for the benchmarks (contract/step_costs.py)."""
        return sitl_step_costs_line(instance, steps, self.per_step_us(steps))


class Simulation:
    """Owns the vehicle, its sensors and the HIL link for one `sitl run` process."""

    def __init__(self, config: LoopConfig, vehicle, actuator_map, sensors, wind, home,
                 link: HilLink, packer: HilPacker, telemetry=None,
                 clock: Callable[[], float] = time.perf_counter, faults=None):
        self.config = config
        self._vehicle = vehicle
        self._actuators = actuator_map
        self._sensors = sensors
        self._wind = wind
        self._home = home
        self._link = link
        self._packer = packer
        self._telemetry = telemetry
        self._faults = faults            # sitl.faults.injector.FaultInjector or None
        self._clock = clock
        self._limited = RateLimitedLog(log)
        self._substeps = substeps_per_sensor_step(config.physics_hz)
        self._dt_s = 1.0 / config.physics_hz
        self._w_cmd_rad_s = np.zeros(vehicle.n_rotors)
        self._servo_cmd_rad = np.zeros(vehicle.n_servos)
        self._wind_ned_m_s = wind.current_ned_m_s
        self._armed = False
        self._applied_count = 0          # link.actuator_count already applied to the commands
        self._pending_sensor = b""       # the last HIL_SENSOR sent, re-sent while paused
        self._truth = None               # the step's Truth: views refreshed by truth_view(), used
        #                                  only until the physics runs (consumers copy what they keep)
        self.t_us = START_TIME_US
        self.steps = 0
        self.resets = 0
        self.phase = Phase.WAITING_FOR_PEER
        self.state_interval_us = DEFAULT_STATE_INTERVAL_US
        self._next_state_us = START_TIME_US
        self._next_telemetry_us = START_TIME_US
        self._next_status_us = START_TIME_US
        self._truth_seq = 0
        self._geodetic_t_us = -1         # sim time of the cached geodetic position below
        self._geodetic_now = (math.nan, math.nan, math.nan)
        self.times = StepTimes()
        self._run_wall_s = 0.0
        self._pace_wall_ref_s = 0.0
        self._pace_t_ref_us = START_TIME_US
        link.command_handler = self._on_command

    # --- the loop ------------------------------------------------------------------------------
    def run(self, should_stop: Callable[[], bool]) -> None:
        """Run until should_stop() is true (checked at least every STOP_CHECK_S)."""
        start_s = self._clock()
        try:
            if not self._wait_for_peer(should_stop):
                return
            start_s = self._clock()        # the real-time factor counts from the link's start
            self.phase = Phase.FREEWHEEL
            log.info("simulation starting at sim t=%.6f s: %s", self.t_us / 1e6, self.phase.value)
            self._pace_reset()
            while not should_stop():
                self._drain_link()
                if self._telemetry is not None and self._telemetry.take_reset_request():
                    self._reset_vehicle()
                if self._faults is not None:
                    self._faults.step(self.t_us)
                self._send_step_messages()
                self._publish()
                if self.phase is Phase.LOCKSTEP:
                    if not self._await_reply(should_stop):
                        break
                else:
                    self._run_free_step(should_stop)
                self._integrate()
                self.t_us += SENSOR_PERIOD_US
                self.steps += 1
                if self.phase is Phase.LOCKSTEP and self.config.speed > 0.0:
                    self._pace(self.config.speed, should_stop)
        finally:
            self._run_wall_s = self._clock() - start_s

    def _wait_for_peer(self, should_stop) -> bool:
        link = self._link
        while not link.has_peer:
            if should_stop():
                return False
            link.service(STOP_CHECK_S)
        return True

    def _drain_link(self) -> None:
        self._link.service(0.0)
        if self._link.actuator_count != self._applied_count:
            self._apply_actuators()

    def _reset_vehicle(self) -> None:
        """Back to rest at home; sim time runs on; the next HIL_SENSOR carries the reset bit."""
        self._vehicle.reset()
        self._sensors.reset()
        self._geodetic_t_us = -1
        self.resets += 1
        log.warning("simulation reset at sim t=%.6f s: vehicle at rest at home", self.t_us / 1e6)

    def _send_step_messages(self) -> None:
        clock = self._clock
        t0 = clock()
        t_us = self.t_us
        truth = self._vehicle.truth_view()
        self._truth = truth
        sample = self._sensors.sample_hil_sensor(t_us, truth)
        gps = self._sensors.sample_gps(t_us, truth)
        t1 = clock()
        packer, link = self._packer, self._link
        self._pending_sensor = packer.pack_hil_sensor(sample)
        link.send(self._pending_sensor)
        if gps is not None:
            link.send(packer.pack_hil_gps(gps))
        if self.state_interval_us > 0 and t_us >= self._next_state_us:
            self._next_state_us = _next_due(self._next_state_us, t_us, self.state_interval_us)
            link.send(self._pack_state(truth))
        self.times.sensors += t1 - t0
        self.times.send += clock() - t1

    def _pack_state(self, truth) -> bytes:
        lat_deg, lon_deg, alt_m = self._geodetic(truth)
        vn, ve, vd = truth.vel_ned_m_s.tolist()
        wn, we, wd = self._wind_ned_m_s.tolist()
        tas_m_s = math.sqrt((vn - wn) ** 2 + (ve - we) ** 2 + (vd - wd) ** 2)
        ias_m_s = equivalent_airspeed_m_s(tas_m_s, alt_m)
        return self._packer.pack_hil_state_quaternion(self.t_us, truth, lat_deg, lon_deg, alt_m,
                                                      ias_m_s, tas_m_s)

    def _geodetic(self, truth) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) of this step's truth, computed once per step."""
        if self._geodetic_t_us != self.t_us:
            try:
                self._geodetic_now = ned_to_geodetic(self._home, truth.pos_ned_m)
            except ValueError:
                self._geodetic_now = (math.nan, math.nan, math.nan)
            self._geodetic_t_us = self.t_us
        return self._geodetic_now

    def _publish(self) -> None:
        telemetry = self._telemetry
        if telemetry is None:
            return
        t_us = self.t_us
        if t_us < self._next_telemetry_us and t_us < self._next_status_us:
            return
        t0 = self._clock()
        if t_us >= self._next_telemetry_us:
            self._next_telemetry_us = _next_due(self._next_telemetry_us, t_us, TELEMETRY_INTERVAL_US)
            if telemetry.truth_heard:       # nobody subscribed: nothing built, nothing encoded
                truth = self._truth
                telemetry.publish_truth(self._truth_seq, t_us, truth, self._geodetic(truth),
                                        self._armed, self._wind_ned_m_s)
                self._truth_seq += 1        # counts the samples put, as the autopilot's seq do
        if t_us >= self._next_status_us:
            self._next_status_us = _next_due(self._next_status_us, t_us, STATUS_INTERVAL_US)
            telemetry.publish_status(self.status())
        self.times.telemetry += self._clock() - t0

    def _await_reply(self, should_stop) -> bool:
        """Lockstep: wait for the reply to the pending HIL_SENSOR, pausing if it does not come."""
        link, clock = self._link, self._clock
        target = self._applied_count
        start_s = clock()
        paused = False
        event_s = start_s + PAUSE_AFTER_S        # next pause / re-send moment
        generation = link.peer_generation
        while link.actuator_count == target:
            if should_stop():
                self.times.wait += clock() - start_s
                return False
            now = clock()
            if link.peer_generation != generation:    # a new autopilot took over: give it the step
                generation = link.peer_generation
                link.send(self._pending_sensor)
            if now >= event_s:
                if not paused:
                    paused = True
                    link.counters.pause += 1
                    log.warning("autopilot silent for %.1f s at sim t=%.6f s; simulation paused",
                                now - start_s, self.t_us / 1e6)
                link.send(self._pending_sensor)
                event_s = now + RESEND_PERIOD_S
            link.service(min(event_s - now, STOP_CHECK_S))
        end_s = clock()
        if paused:
            log.warning("autopilot replied after %.1f s; simulation resumed at sim t=%.6f s",
                        end_s - start_s, self.t_us / 1e6)
            self._pace_reset()
        self.times.wait += end_s - start_s
        self._apply_actuators()
        return True

    def _run_free_step(self, should_stop) -> None:
        """Freewheel / free running: service the link until this step's real-time deadline;
        in freewheel, an actuator message with the lockstep flag ends the wait (lockstep)."""
        link, clock = self._link, self._clock
        speed = self.config.speed if self.config.speed > 0.0 else 1.0
        start_s = clock()
        deadline_s = self._deadline_s(self.t_us + SENSOR_PERIOD_US, speed)
        while self.phase is not Phase.LOCKSTEP and not should_stop():
            if link.actuator_count != self._applied_count:
                self._apply_actuators()
                continue
            now = clock()
            if now >= deadline_s:
                break
            link.service(min(deadline_s - now, STOP_CHECK_S))
        self.times.wait += clock() - start_s

    def _enter_linked_phase(self) -> None:
        """First actuator message: lockstep if both sides want it, else free running."""
        if self.config.lockstep and self._link.actuator_flags & _LOCKSTEP_FLAG:
            self.phase = Phase.LOCKSTEP
        else:
            self.phase = Phase.FREE_RUNNING
            if self.config.lockstep:
                log.warning("the autopilot's actuator messages do not set the lockstep flag: "
                            "running free in real time")
        log.info("first actuator message at sim t=%.6f s: %s", self.t_us / 1e6, self.phase.value)
        self._pace_reset()

    def _apply_actuators(self) -> None:
        link = self._link
        self._applied_count = link.actuator_count
        self._armed = bool(link.actuator_mode & _ARMED)
        invalid = self._actuators.apply(link.controls, self._armed, self._w_cmd_rad_s,
                                        self._servo_cmd_rad)
        if invalid:
            link.counters.actuator_invalid += invalid
            self._limited.warning("actuator_invalid", "clamped %d invalid actuator value(s) "
                                  "(NaN, inf or out of range) at sim t=%.6f s", invalid,
                                  self.t_us / 1e6)
        if self.phase is Phase.FREEWHEEL:
            self._enter_linked_phase()

    def _integrate(self) -> None:
        t0 = self._clock()
        wind = self._wind.advance(_SENSOR_PERIOD_S)   # held over the substeps
        if self._faults is not None:
            wind = self._faults.wind_ned_m_s(wind)       # plus a gust
        self._wind_ned_m_s = wind
        self._vehicle.step_n(self._substeps, self._dt_s, self._w_cmd_rad_s, self._servo_cmd_rad,
                             self._wind_ned_m_s)
        self.times.physics += self._clock() - t0

    # --- pacing --------------------------------------------------------------------------------
    def _pace_reset(self) -> None:
        self._pace_wall_ref_s = self._clock()
        self._pace_t_ref_us = self.t_us

    def _deadline_s(self, t_us: int, speed: float) -> float:
        deadline = self._pace_wall_ref_s + (t_us - self._pace_t_ref_us) * 1e-6 / speed
        if self._clock() - deadline > MAX_PACE_LAG_S:
            self._pace_reset()
            deadline = self._pace_wall_ref_s + SENSOR_PERIOD_US * 1e-6 / speed
        return deadline

    def _pace(self, speed: float, should_stop) -> None:
        """Wait (servicing the link) until the wall time of sim time t_us at `speed`."""
        clock = self._clock
        start_s = clock()
        deadline_s = self._deadline_s(self.t_us, speed)
        now = start_s
        while now < deadline_s and not should_stop():
            self._link.service(min(deadline_s - now, STOP_CHECK_S))
            now = clock()
        self.times.pace += now - start_s

    # --- commands from the autopilot -----------------------------------------------------------
    def _on_command(self, msg) -> int:
        if msg.command != mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            return mavlink.MAV_RESULT_UNSUPPORTED
        msg_id, interval = msg.param1, msg.param2
        if not (math.isfinite(msg_id) and math.isfinite(interval)):
            return mavlink.MAV_RESULT_DENIED
        msg_id = int(msg_id)
        if msg_id in _FIXED_RATE_MSG_IDS:
            return mavlink.MAV_RESULT_DENIED        # fixed by the sensor models (250 Hz / 10 Hz)
        if msg_id != _STATE_MSG_ID:
            return mavlink.MAV_RESULT_UNSUPPORTED
        if interval == -1:
            self.state_interval_us = -1
        elif interval == 0:
            self.state_interval_us = DEFAULT_STATE_INTERVAL_US
        elif interval > 0:
            self.state_interval_us = int(interval)
        else:
            return mavlink.MAV_RESULT_DENIED
        self._next_state_us = self.t_us
        log.info("HIL_STATE_QUATERNION interval set to %s by the autopilot",
                 "disabled" if self.state_interval_us < 0 else f"{self.state_interval_us} us")
        return mavlink.MAV_RESULT_ACCEPTED

    # --- reports -------------------------------------------------------------------------------
    def status(self) -> dict:
        status = {
            "time_usec": self.t_us,
            "steps": self.steps,
            "resets": self.resets,
            "phase": self.phase.name.lower(),
            "peer": self._link.peer_description(),
            "armed": self._armed,
            "counters": self._link.counters.as_dict(),
        }
        if self._faults is not None:
            status.update(self._faults.status())
        return status

    def summary(self) -> str:
        sim_s = (self.t_us - START_TIME_US) * 1e-6
        wall_s = self._run_wall_s
        factor = sim_s / wall_s if wall_s > 0 else 0.0
        per_step = " ".join(f"{k}={v:.1f}" for k, v in self.times.per_step_us(self.steps).items())
        return (f"sim t={self.t_us / 1e6:.6f} s steps={self.steps} wall={wall_s:.2f} s "
                f"real_time_factor={factor:.2f} phase={self.phase.name.lower()} resets={self.resets} "
                f"counters: {self._link.counters.summary()} per_step_us: {per_step}")


def equivalent_airspeed_m_s(true_airspeed_m_s: float, alt_m: float) -> float:
    """Indicated (equivalent) airspeed: TAS * sqrt(rho / rho_sea_level), ISA density."""
    if not math.isfinite(alt_m):
        return math.nan
    return true_airspeed_m_s * math.sqrt(isa(alt_m).density_kg_m3 / _ISA_SEA_LEVEL_DENSITY)


def _next_due(due_us: int, t_us: int, interval_us: int) -> int:
    """The next due time on the grid due_us + k * interval_us strictly after t_us."""
    if interval_us <= 0:
        return t_us + SENSOR_PERIOD_US
    due_us += interval_us
    if due_us <= t_us:
        due_us += ((t_us - due_us) // interval_us + 1) * interval_us
    return due_us
