"""In-process closed loop: sitl physics (1 kHz) + sitl sensors (250 Hz) + autopilot FlightCore.

No sockets: each 4 ms sensor step samples HIL_SENSOR (and HIL_GPS when due) from the truth,
hands them to FlightCore, runs FlightCore.control, maps the 16 controls through the
simulator's actuator map and integrates four 1 ms physics steps with the commands held,
the same order as the lockstep loop (sensors for step k -> actuators -> integrate to k+1).

Faults both ways: `sim_fault(spec)` schedules a simulator fault the autopilot is not told about
(sitl/faults: motor, prop, gps-jam, gps-spoof, gust; the `sitl run --fault` language), and
`injection` is the autopilot's MAV_CMD_INJECT_FAILURE state (autopilot/faults), applied to the
samples, the fixes and the motor outputs as autopilot/app.py applies it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from autopilot.airframe import load_autopilot_airframe
from autopilot.faults.injection import FailureInjection
from autopilot.faults.sensor_path import SensorFaults
from autopilot.flight_core import FlightCore
from autopilot.hil.messages import GpsFix
from autopilot.wiring import motor_channels
from autopilot.setpoint import Setpoint
from sitl.actuators import ActuatorMap
from sitl.airframe import load_airframe
from sitl.dynamics import PhysicsParams, Vehicle
from sitl.environment.wind import Wind
from sitl.faults.injector import FaultInjector
from sitl.faults.spec import parse_fault_spec
from sitl.geo import DEFAULT_HOME
from sitl.sensors import SensorSuite

PHYSICS_DT_S = 0.001       # 1 kHz physics
SUBSTEPS = 4               # physics steps per sensor step: 250 Hz sensors and control
from contract.hil_timing import SENSOR_PERIOD_US  # noqa: E402


@dataclass
class Log:
    """Recorded trajectory, one row per sensor step."""
    t_s: list = field(default_factory=list)
    pos: list = field(default_factory=list)        # truth NED m
    vel: list = field(default_factory=list)        # truth NED m/s
    est_pos: list = field(default_factory=list)    # estimate NED m
    tilt_deg: list = field(default_factory=list)   # truth tilt
    on_ground: list = field(default_factory=list)

    def arrays(self):
        return (np.array(self.t_s), np.array(self.pos), np.array(self.vel), np.array(self.est_pos),
                np.array(self.tilt_deg), np.array(self.on_ground))


class ClosedLoop:
    def __init__(self, airframe: str, noise: bool = True, seed: int = 1, wind_ned_m_s=(0.0, 0.0, 0.0),
                 turbulence_m_s: float = 0.0, params: dict | None = None, sensor_params=None) -> None:
        sim_airframe = load_airframe(airframe)
        self.vehicle = Vehicle(sim_airframe, PhysicsParams(home_alt_m=DEFAULT_HOME.alt_m))   # as `sitl run`
        self.sensors = SensorSuite(DEFAULT_HOME, seed=seed, noise=noise, params=sensor_params)
        self.actuators = ActuatorMap(sim_airframe)
        self.wind = Wind(mean_ned_m_s=wind_ned_m_s, turbulence_m_s=turbulence_m_s, seed=seed)
        self._wind_mean = np.zeros(3)
        self._wind_start_us = 0
        self._wind_ramp_us = 1
        self._wind_now = np.zeros(3)
        ap_airframe = load_autopilot_airframe(airframe)
        self.core = FlightCore(ap_airframe, params or {})
        self.sim_faults = FaultInjector(self.vehicle, self.sensors.gps.interference)
        self._motor_channels = motor_channels(ap_airframe)
        self.injection = FailureInjection(len(self._motor_channels))
        self._sensor_faults = SensorFaults(self.injection)
        self.t_us = 0
        self.controls = np.zeros(16)
        self.w_cmd, self.servo_cmd = self.actuators.new_outputs()
        self.armed = False
        self.log = Log()
        self.wall_s = 0.0
        self.steps = 0

    def set_wind(self, wind_ned_m_s, turbulence_m_s, ramp_s: float, seed: int = 1) -> None:
        """From now on: a mean wind (NED m/s) rising linearly from 0 over ramp_s seconds, plus
        the simulator's Gauss-Markov turbulence (1-sigma per axis, m/s)."""
        self.wind = Wind(mean_ned_m_s=(0.0, 0.0, 0.0), turbulence_m_s=turbulence_m_s, seed=seed)
        self._wind_mean = np.array(wind_ned_m_s, dtype=float)
        self._wind_start_us = self.t_us
        self._wind_ramp_us = max(1, int(ramp_s * 1e6))

    def sim_fault(self, spec: str) -> None:
        """Schedule a simulator fault (docs/faults.md spec language, times in sim time)."""
        self.sim_faults.add(parse_fault_spec(spec, self.vehicle.n_rotors), self.t_us)

    def step(self, setpoint: Setpoint) -> None:
        start = time.perf_counter()
        self.sim_faults.step(self.t_us)
        truth = self.vehicle.truth()
        s = self.sensors.sample_hil_sensor(self.t_us, truth)
        self._on_sensor((s.xacc, s.yacc, s.zacc), (s.xgyro, s.ygyro, s.zgyro), (s.xmag, s.ymag, s.zmag),
                        s.abs_pressure, s.temperature, s.fields_updated)
        fix = self.sensors.sample_gps(self.t_us, truth)
        if fix is not None:
            self._on_gps(GpsFix(self.t_us, fix.fix_type, fix.lat_deg, fix.lon_deg, fix.alt_m,
                                tuple(fix.vel_ned_m_s), fix.eph_m, fix.epv_m, fix.satellites_visible))
        self.core.control(self.t_us, setpoint, self.armed, self.controls)
        if self.injection.any_active:
            for motor in self.injection.stopped_motors():     # an injected motor failure: its output stops
                self.controls[self._motor_channels[motor]] = 0.0
        self.actuators.apply(self.controls, self.armed, self.w_cmd, self.servo_cmd)
        ramp = min(1.0, max(0.0, (self.t_us - self._wind_start_us) / self._wind_ramp_us))
        np.multiply(self._wind_mean, ramp, out=self._wind_now)
        self._wind_now += self.wind.advance(SUBSTEPS * PHYSICS_DT_S)
        wind = self.sim_faults.wind_ned_m_s(self._wind_now)
        self.vehicle.step_n(SUBSTEPS, PHYSICS_DT_S, self.w_cmd, self.servo_cmd, wind)
        self.t_us += SENSOR_PERIOD_US
        self.wall_s += time.perf_counter() - start
        self.steps += 1
        self._record(truth)

    def _on_sensor(self, accel, gyro, mag, abs_pressure_hpa, temperature_c, fields_updated) -> None:
        """core.on_sensor, through the injected sensor failures when some are active."""
        if self.injection.any_active:
            f = self._sensor_faults
            f.sample(accel, gyro, mag, abs_pressure_hpa, fields_updated)
            accel, gyro, mag = f.accel_frd_m_s2, f.gyro_frd_rad_s, f.mag_frd_gauss
            abs_pressure_hpa, fields_updated = float(f.abs_pressure_hpa[0]), f.fields_updated
        self.core.on_sensor(self.t_us, accel, gyro, mag, abs_pressure_hpa, temperature_c, fields_updated)

    def _on_gps(self, fix: GpsFix) -> None:
        """core.on_gps, through the injected GPS failure when one is active (None: dropped)."""
        if self.injection.any_active:
            fix = self._sensor_faults.fix(fix)
            if fix is None:
                return
        self.core.on_gps(self.t_us, fix.lat_deg, fix.lon_deg, fix.alt_m, fix.vel_ned_m_s, fix.eph_m, fix.epv_m,
                         fix.fix_type, fix.satellites)

    def _record(self, truth) -> None:
        log = self.log
        log.t_s.append(self.t_us * 1e-6)
        log.pos.append(truth.pos_ned_m)
        log.vel.append(truth.vel_ned_m_s)
        log.est_pos.append(self.core.state.pos_ned_m.copy())
        q = truth.q_ned_frd
        cos_tilt = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
        log.tilt_deg.append(math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt)))))
        log.on_ground.append(bool(truth.on_ground))

    def run(self, duration_s: float, setpoint: Setpoint) -> None:
        for _ in range(int(round(duration_s * 1e6 / SENSOR_PERIOD_US))):
            self.step(setpoint)

    def run_until(self, condition, timeout_s: float, setpoint: Setpoint) -> float:
        """Step until condition() is true; returns the sim time it took, raises on timeout."""
        t0 = self.t_us
        while not condition():
            if (self.t_us - t0) * 1e-6 > timeout_s:
                raise AssertionError(f"condition not reached within {timeout_s} s of sim time "
                                     f"(flags {self.core.estimate.flags})")
            self.step(setpoint)
        return (self.t_us - t0) * 1e-6

    def truth(self):
        return self.vehicle.truth()

    @property
    def us_per_step(self) -> float:
        return self.wall_s / max(1, self.steps) * 1e6
